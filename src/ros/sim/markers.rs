//! The sim node's `visualization_msgs/MarkerArray` for RViz and Foxglove: the simulator
//! core's scene (`sim/scene.rs`) as markers in the frame [`FRAME`], in metres, x right and y
//! up as `LanderState.position`. Lander i of a `--landers N` process draws in marker
//! namespace `<its namespace>/...` shifted by `i * LANDER_SPACING` metres in x, so the
//! landers stand side by side instead of on top of each other.
use glam::DVec2;

use crate::ros::graph::msgs::{
    ColorRgba, Header, LanderState, Marker, MarkerArray, Point, Time, MARKER_ADD, MARKER_DELETE,
    MARKER_LINE_LIST, MARKER_LINE_STRIP, MARKER_TRIANGLE_LIST,
};
use crate::sim::action::Thrust;
use crate::sim::scene::Scene;
use crate::sim::W;

/// The fixed frame the markers are in (RViz's default fixed frame).
pub const FRAME: &str = "map";
/// The x shift between neighbouring landers' worlds: the world's width and 2 m of space.
pub const LANDER_SPACING: f64 = W + 2.0;

const fn rgb(r: u8, g: u8, b: u8) -> ColorRgba {
    ColorRgba {
        r: r as f32 / 255.0,
        g: g as f32 / 255.0,
        b: b as f32 / 255.0,
        a: 1.0,
    }
}

const GROUND: ColorRgba = rgb(255, 255, 255);
const POLE: ColorRgba = rgb(255, 255, 255);
const PENNANT: ColorRgba = rgb(204, 204, 0);
const LANDER: ColorRgba = rgb(128, 102, 230);
const OUTLINE: ColorRgba = rgb(77, 77, 128);
const TOUCHING: ColorRgba = rgb(0, 200, 0);
const FLAME: ColorRgba = rgb(255, 127, 127);
/// Line width of the line markers, metres.
const LINE: f64 = 0.05;

/// The marker ids of one lander: the same id is replaced, state after state.
pub mod id {
    pub const TERRAIN: i32 = 0;
    pub const POLES: i32 = 1;
    pub const PENNANTS: i32 = 2;
    pub const BODY: i32 = 3;
    pub const BODY_OUTLINE: i32 = 4;
    pub const LEGS: [i32; 2] = [5, 6];
    pub const FLAMES: i32 = 7;
}

/// The thrust the state says was applied in the step that led to it.
pub fn thrust_of(state: &LanderState) -> Thrust {
    let side = state.side_engine as f64;
    Thrust {
        main: state.main_engine as f64,
        side: side.abs(),
        direction: side.signum(),
    }
}

/// A convex polygon as a fan of triangles.
fn triangles(polygon: &[DVec2]) -> Vec<DVec2> {
    (1..polygon.len() - 1)
        .flat_map(|i| [polygon[0], polygon[i], polygon[i + 1]])
        .collect()
}

/// The markers of one lander's `scene` after `state`, stamped `stamp`.
pub fn markers(
    scene: &Scene,
    state: &LanderState,
    stamp: Time,
    ns: &str,
    index: usize,
) -> MarkerArray {
    let shift = DVec2::new(index as f64 * LANDER_SPACING, 0.0);
    let point = |p: DVec2| {
        let p = p + shift;
        Point {
            x: p.x,
            y: p.y,
            z: 0.0,
        }
    };
    let marker = |id: i32, kind: i32, color: ColorRgba, points: Vec<DVec2>| {
        let line = kind == MARKER_LINE_STRIP || kind == MARKER_LINE_LIST;
        Marker {
            header: Header {
                stamp,
                frame_id: FRAME.into(),
            },
            ns: ns.into(),
            id,
            kind,
            action: MARKER_ADD,
            scale: if line {
                Point {
                    x: LINE,
                    y: 0.0,
                    z: 0.0,
                }
            } else {
                Point {
                    x: 1.0,
                    y: 1.0,
                    z: 1.0,
                }
            },
            color,
            points: points.into_iter().map(point).collect(),
            ..Marker::default()
        }
    };
    let mut out = vec![
        marker(
            id::TERRAIN,
            MARKER_LINE_STRIP,
            GROUND,
            scene.terrain.to_vec(),
        ),
        marker(
            id::POLES,
            MARKER_LINE_LIST,
            POLE,
            scene.flags.iter().flat_map(|(pole, _)| *pole).collect(),
        ),
        marker(
            id::PENNANTS,
            MARKER_TRIANGLE_LIST,
            PENNANT,
            scene
                .flags
                .iter()
                .flat_map(|(_, pennant)| *pennant)
                .collect(),
        ),
        marker(
            id::BODY,
            MARKER_TRIANGLE_LIST,
            LANDER,
            triangles(&scene.body),
        ),
        marker(
            id::BODY_OUTLINE,
            MARKER_LINE_STRIP,
            OUTLINE,
            scene.body.iter().chain(&scene.body[..1]).copied().collect(),
        ),
    ];
    for (k, leg) in scene.legs.iter().enumerate() {
        let color = if scene.legs_contact[k] {
            TOUCHING
        } else {
            LANDER
        };
        out.push(marker(
            id::LEGS[k],
            MARKER_TRIANGLE_LIST,
            color,
            triangles(leg),
        ));
    }
    let flames: Vec<DVec2> = scene
        .flames(&thrust_of(state))
        .into_iter()
        .flatten()
        .collect();
    let mut flame = marker(id::FLAMES, MARKER_TRIANGLE_LIST, FLAME, flames);
    if flame.points.is_empty() {
        // Engines off: the flame marker is taken away rather than left empty.
        flame.action = MARKER_DELETE;
    }
    out.push(flame);
    MarkerArray { markers: out }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Action, LanderConfig, LunarLander};

    #[test]
    fn the_body_outline_is_the_lander_polygon_shifted_per_lander() {
        let mut env = LunarLander::new(LanderConfig::default(), 1).unwrap();
        let step = env.step(Action::Discrete(2)).unwrap();
        let pose = env.pose();
        let state = LanderState::new(Time::default(), 1, 1, env.observation(), &pose, Some(&step));
        let scene = env.scene();
        for index in [0, 3] {
            let m = markers(&scene, &state, Time::default(), "/lander_3", index);
            let outline = &m.markers[id::BODY_OUTLINE as usize];
            assert_eq!(outline.points.len(), 7, "closed");
            let origin =
                DVec2::from(pose.position) + DVec2::new(index as f64 * LANDER_SPACING, 0.0);
            let first = DVec2::new(outline.points[0].x, outline.points[0].y);
            let expect =
                origin + DVec2::from_angle(pose.angle).rotate(DVec2::new(-14.0, 17.0) / 30.0);
            assert!((first - expect).length() < 1e-9);
            assert!(m
                .markers
                .iter()
                .all(|k| k.ns == "/lander_3" && k.header.frame_id == FRAME));
        }
        let m = markers(&scene, &state, Time::default(), "/lander", 0);
        let flames = &m.markers[id::FLAMES as usize];
        assert_eq!(
            (flames.action, flames.points.len()),
            (MARKER_ADD, 3),
            "the main engine fired"
        );
    }

    #[test]
    fn legs_turn_green_on_the_ground_and_flames_go_when_the_engines_stop() {
        let mut env = LunarLander::new(LanderConfig::default(), 4).unwrap();
        let mut last = None;
        while !env.is_done() {
            last = Some(env.step(Action::Discrete(0)).unwrap());
        }
        let state = LanderState::new(
            Time::default(),
            1,
            1,
            env.observation(),
            &env.pose(),
            last.as_ref(),
        );
        let scene = env.scene();
        let m = markers(&scene, &state, Time::default(), "/lander", 0);
        for k in 0..2 {
            let leg = &m.markers[id::LEGS[k] as usize];
            assert_eq!(leg.color == TOUCHING, scene.legs_contact[k]);
        }
        assert_eq!(m.markers[id::FLAMES as usize].action, MARKER_DELETE);
    }
}
