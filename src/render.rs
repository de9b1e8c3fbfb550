//! `lander render`: episodes drawn as Gymnasium's `render_mode="rgb_array"` draws them
//! (600 × 400, the same colours and shapes: black sky over the white ground, the purple
//! lander and legs with their dark outline, white flag poles with yellow pennants; the flame
//! particles are drawn as one flame per engine, scaled by its power), into an animated GIF at
//! 50 fps. `tiny-skia` rasterises without anti-aliasing, like pygame's polygon fills, so every
//! pixel is one of the few colours of a fixed global palette and `gif` encodes the frames
//! losslessly, with no quantisation. The figure is written to a temporary file and renamed.
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use glam::DVec2;
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::learn::policy::Actor;
use crate::learn::rollout::act;
use crate::ros::bags::format::BagError;
use crate::ros::bags::reader::read_markers;
use crate::ros::graph::msgs::{MarkerArray, Point, MARKER_ADD};
use crate::ros::sim::markers::id;
use crate::sim::heuristic::heuristic;
use crate::sim::scene::Scene;
use crate::sim::{LunarLander, Outcome, SimError, SCALE, VIEWPORT_H, VIEWPORT_W};

pub const WIDTH: u16 = VIEWPORT_W as u16;
pub const HEIGHT: u16 = VIEWPORT_H as u16;

/// Gymnasium's colours, in palette order.
pub const WHITE: [u8; 3] = [255, 255, 255];
pub const BLACK: [u8; 3] = [0, 0, 0];
/// The lander's and the legs' fill (`color1`) and outline (`color2`).
pub const LANDER: [u8; 3] = [128, 102, 230];
pub const OUTLINE: [u8; 3] = [77, 77, 128];
pub const PENNANT: [u8; 3] = [204, 204, 0];
/// A fresh flame particle's colour in Gymnasium (ttl near 1).
pub const FLAME: [u8; 3] = [255, 127, 127];
pub const PALETTE: [[u8; 3]; 6] = [WHITE, BLACK, LANDER, OUTLINE, PENNANT, FLAME];

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("writing the GIF {path}: {source}")]
    Gif {
        path: PathBuf,
        #[source]
        source: gif::EncodingError,
    },
    #[error("{0}: the animation is written as .gif")]
    Format(PathBuf),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Bag(#[from] BagError),
    #[error("{path}: marker array {index} does not hold the sim node's scene (terrain, flags, body, legs)")]
    NotAScene { path: PathBuf, index: usize },
}

/// The scene and flames a marker array of the sim node shows, the lander's x shift
/// (`--landers N`) taken off. None if a part is missing or malformed.
pub fn scene_from_markers(m: &MarkerArray) -> Option<(Scene, Vec<[DVec2; 3]>)> {
    let points = |id: i32| m.markers.iter().find(|k| k.id == id).map(|k| &k.points);
    let shift = points(id::TERRAIN)?.first()?.x;
    let at = |q: &Point| DVec2::new(q.x - shift, q.y);
    let fixed = |id: i32, n: usize| -> Option<Vec<DVec2>> {
        let p = points(id)?;
        (p.len() == n).then(|| p.iter().map(at).collect())
    };
    let terrain = fixed(id::TERRAIN, crate::sim::terrain::CHUNKS)?;
    let poles = fixed(id::POLES, 4)?;
    let pennants = fixed(id::PENNANTS, 6)?;
    let outline = fixed(id::BODY_OUTLINE, 7)?;
    // Each leg is a fan of two triangles: corners 0, 1, 2 and 0, 2, 3.
    let leg = |k: usize| -> Option<[DVec2; 4]> {
        let t = fixed(id::LEGS[k], 6)?;
        Some([t[0], t[1], t[2], t[5]])
    };
    let touching = |k: usize| {
        m.markers
            .iter()
            .find(|x| x.id == id::LEGS[k])
            .is_some_and(|x| x.color.g > x.color.r)
    };
    let flames = m
        .markers
        .iter()
        .find(|k| k.id == id::FLAMES && k.action == MARKER_ADD)
        .map(|k| {
            k.points
                .chunks_exact(3)
                .map(|t| [at(&t[0]), at(&t[1]), at(&t[2])])
                .collect()
        })
        .unwrap_or_default();
    let body: [DVec2; 6] = outline[..6].try_into().ok()?;
    let scene = Scene {
        terrain: terrain.try_into().ok()?,
        flags: [
            (
                [poles[0], poles[1]],
                [pennants[0], pennants[1], pennants[2]],
            ),
            (
                [poles[2], poles[3]],
                [pennants[3], pennants[4], pennants[5]],
            ),
        ],
        origin: body.iter().sum::<DVec2>() / 6.0,
        angle: 0.0,
        body,
        legs: [leg(0)?, leg(1)?],
        legs_contact: [touching(0), touching(1)],
    };
    Some((scene, flames))
}

/// Renders the markers a bag recorded for the lander in `namespace`, a frame per marker
/// array, each shown as long as it lasted in the recording. Returns the frame count.
pub fn render_bag(bag: &Path, namespace: &str, out: &Path) -> Result<usize, RenderError> {
    let arrays = read_markers(bag, namespace)?;
    let mut frames = Vec::with_capacity(arrays.len());
    for (index, (time, m)) in arrays.iter().enumerate() {
        let (scene, flames) = scene_from_markers(m).ok_or_else(|| RenderError::NotAScene {
            path: bag.to_path_buf(),
            index,
        })?;
        let next = arrays.get(index + 1).map_or(*time, |(t, _)| *t);
        let centiseconds = ((next - time) / 10_000_000).clamp(FRAME_CENTISECONDS as u64, 1000);
        frames.push((scene, flames, centiseconds as u16));
    }
    write_gif(frames.iter().map(|(s, f, d)| (draw(s, f), *d)), out)
}

/// Who flies the rendered episodes.
pub enum Pilot<'a> {
    /// Gymnasium's heuristic.
    Heuristic,
    /// A policy, greedy.
    Policy(&'a Actor),
}

/// How one rendered episode went.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Rendered {
    pub seed: u64,
    pub steps: u32,
    pub frames: usize,
    pub total_reward: f64,
    pub outcome: Option<Outcome>,
}

/// Flies the episodes of `seeds` on `env` (in-process, the simulator core) and writes every
/// state, from the first, as a frame of the GIF `out`.
pub fn render_episodes(
    env: &mut LunarLander,
    pilot: &Pilot,
    seeds: &[u64],
    out: &Path,
) -> Result<Vec<Rendered>, RenderError> {
    let continuous = env.config().continuous;
    let mut done: Vec<Rendered> = Vec::new();
    let mut failure = None;
    let mut seeds = seeds.iter();
    let mut current: Option<Rendered> = None;
    let frames = std::iter::from_fn(|| loop {
        let Some(ep) = current.as_mut() else {
            let &seed = seeds.next()?;
            env.reset(Some(seed));
            current = Some(Rendered {
                seed,
                steps: 0,
                frames: 1,
                total_reward: 0.0,
                outcome: None,
            });
            return Some((draw(&env.scene(), &[]), FRAME_CENTISECONDS));
        };
        if env.is_done() {
            done.push(current.take().expect("an episode in flight"));
            continue;
        }
        let obs = env.observation();
        let action = match pilot {
            Pilot::Heuristic => heuristic(&obs, continuous),
            Pilot::Policy(actor) => crate::local::action(act(actor, &[obs], false)[0].action),
        };
        match env.step(action) {
            Ok(step) => {
                ep.steps += 1;
                ep.frames += 1;
                ep.total_reward += step.reward;
                ep.outcome = step.outcome;
                let scene = env.scene();
                return Some((
                    draw(&scene, &scene.flames(&step.thrust)),
                    FRAME_CENTISECONDS,
                ));
            }
            Err(e) => {
                failure = Some(e);
                return None;
            }
        }
    });
    write_gif(frames, out)?;
    if let Some(e) = failure {
        // Not a whole episode: nothing is left at `out`.
        let _ = std::fs::remove_file(out);
        return Err(e.into());
    }
    done.extend(current);
    Ok(done)
}

/// World metres to pixels: SCALE pixels a metre, y down from the top.
pub fn to_pixels(p: DVec2) -> (f32, f32) {
    ((p.x * SCALE) as f32, (VIEWPORT_H - p.y * SCALE) as f32)
}

fn paint(rgb: [u8; 3]) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color(Color::from_rgba8(rgb[0], rgb[1], rgb[2], 255));
    paint.anti_alias = false;
    paint
}

fn polygon(points: &[DVec2]) -> Option<tiny_skia::Path> {
    let mut path = PathBuilder::new();
    for (i, &p) in points.iter().enumerate() {
        let (x, y) = to_pixels(p);
        if i == 0 {
            path.move_to(x, y);
        } else {
            path.line_to(x, y);
        }
    }
    path.close();
    path.finish()
}

fn fill(pixmap: &mut Pixmap, points: &[DVec2], rgb: [u8; 3]) {
    if let Some(path) = polygon(points) {
        pixmap.fill_path(
            &path,
            &paint(rgb),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
}

fn outline(pixmap: &mut Pixmap, points: &[DVec2], rgb: [u8; 3]) {
    if let Some(path) = polygon(points) {
        pixmap.stroke_path(
            &path,
            &paint(rgb),
            &Stroke::default(),
            Transform::identity(),
            None,
        );
    }
}

/// One frame: the scene, with `flames` (triangles, as `Scene::flames` makes them).
pub fn draw(scene: &Scene, flames: &[[DVec2; 3]]) -> Pixmap {
    let mut pixmap = Pixmap::new(WIDTH.into(), HEIGHT.into()).expect("600 × 400 is a valid size");
    pixmap.fill(Color::WHITE);
    let top = VIEWPORT_H / SCALE;
    for pair in scene.terrain.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        fill(
            &mut pixmap,
            &[a, b, DVec2::new(b.x, top), DVec2::new(a.x, top)],
            BLACK,
        );
    }
    for flame in flames {
        fill(&mut pixmap, flame, FLAME);
    }
    for part in std::iter::once(&scene.body[..]).chain(scene.legs.iter().map(|l| &l[..])) {
        fill(&mut pixmap, part, LANDER);
        outline(&mut pixmap, part, OUTLINE);
    }
    for (pole, pennant) in &scene.flags {
        outline(&mut pixmap, pole, WHITE);
        fill(&mut pixmap, pennant, PENNANT);
    }
    pixmap
}

/// The palette index of every pixel (each is one of the palette's colours: nothing is
/// anti-aliased).
pub fn indexed(pixmap: &Pixmap) -> Vec<u8> {
    pixmap
        .data()
        .chunks_exact(4)
        .map(|px| {
            PALETTE
                .iter()
                .position(|c| c[..] == px[..3])
                .expect("only palette colours are drawn") as u8
        })
        .collect()
}

/// A state's frame lasts 2 centiseconds: 50 fps, Gymnasium's metadata["render_fps"].
pub const FRAME_CENTISECONDS: u16 = 2;

/// Writes the frames (each with how many centiseconds it shows) as an animated GIF, looping.
pub fn write_gif(
    frames: impl IntoIterator<Item = (Pixmap, u16)>,
    out: &Path,
) -> Result<usize, RenderError> {
    if out.extension().is_none_or(|e| e != "gif") {
        return Err(RenderError::Format(out.to_path_buf()));
    }
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = out.with_file_name(format!(".{name}.partial"));
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RenderError::Io { path, source }
    };
    let gif_error = |source| RenderError::Gif {
        path: out.to_path_buf(),
        source,
    };
    let written = (|| {
        let file = File::create(&tmp).map_err(io(&tmp))?;
        let palette: Vec<u8> = PALETTE.concat();
        let mut encoder =
            gif::Encoder::new(BufWriter::new(file), WIDTH, HEIGHT, &palette).map_err(gif_error)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(gif_error)?;
        let mut count = 0;
        for (pixmap, delay) in frames {
            let frame = gif::Frame {
                width: WIDTH,
                height: HEIGHT,
                buffer: indexed(&pixmap).into(),
                delay,
                ..gif::Frame::default()
            };
            encoder.write_frame(&frame).map_err(gif_error)?;
            count += 1;
        }
        encoder.into_inner().map_err(gif_error)?;
        Ok(count)
    })();
    match written {
        Ok(count) => {
            std::fs::rename(&tmp, out).map_err(io(out))?;
            Ok(count)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::action::Thrust;
    use crate::sim::{Action, LanderConfig, LunarLander};

    fn colour_at(pixmap: &Pixmap, (x, y): (f32, f32)) -> [u8; 3] {
        let i = 4 * (y as usize * WIDTH as usize + x as usize);
        let d = pixmap.data();
        [d[i], d[i + 1], d[i + 2]]
    }

    #[test]
    fn a_frame_has_gymnasium_s_layout_and_colours() {
        let mut env = LunarLander::new(LanderConfig::default(), 5).unwrap();
        env.step(Action::Discrete(2)).unwrap();
        let scene = env.scene();
        let thrust = Thrust {
            main: 1.0,
            side: 0.0,
            direction: 0.0,
        };
        let frame = draw(&scene, &scene.flames(&thrust));
        // Sky above the ground, ground below it, the lander at its origin.
        assert_eq!(colour_at(&frame, (50.0, 5.0)), BLACK);
        assert_eq!(colour_at(&frame, (300.0, 395.0)), WHITE);
        let (x, y) = to_pixels(scene.origin);
        assert_eq!(colour_at(&frame, (x, y)), LANDER);
        // The main flame below the body.
        let below = scene.origin + DVec2::from_angle(scene.angle).rotate(DVec2::new(0.0, -0.5));
        assert_eq!(colour_at(&frame, to_pixels(below)), FLAME);
        // A pennant beside the left flag pole.
        let pennant = scene.flags[0].1;
        let inside = (pennant[0] + pennant[1] + pennant[2]) / 3.0;
        assert_eq!(colour_at(&frame, to_pixels(inside)), PENNANT);
        assert!(indexed(&frame)
            .iter()
            .all(|&i| (i as usize) < PALETTE.len()));
    }

    #[test]
    fn a_recorded_marker_array_gives_back_the_scene() {
        use crate::ros::graph::msgs::{LanderState, Time};
        use crate::ros::sim::markers::markers;
        let mut env = LunarLander::new(LanderConfig::default(), 8).unwrap();
        let mut step = env.step(Action::Discrete(2)).unwrap();
        for _ in 0..30 {
            step = env.step(Action::Discrete(1)).unwrap();
        }
        let state = LanderState::new(
            Time::default(),
            1,
            31,
            env.observation(),
            &env.pose(),
            Some(&step),
        );
        let scene = env.scene();
        let (back, flames) =
            scene_from_markers(&markers(&scene, &state, Time::default(), "/l", 2)).unwrap();
        let close =
            |a: &[DVec2], b: &[DVec2]| a.iter().zip(b).all(|(p, q)| (*p - *q).length() < 1e-9);
        assert!(close(&back.terrain, &scene.terrain) && close(&back.body, &scene.body));
        for k in 0..2 {
            assert!(close(&back.legs[k], &scene.legs[k]));
            assert!(close(&back.flags[k].1, &scene.flags[k].1));
        }
        assert_eq!(back.legs_contact, scene.legs_contact);
        let thrust = crate::ros::sim::markers::thrust_of(&state);
        assert_eq!(flames.len(), scene.flames(&thrust).len());
        assert!(scene_from_markers(&MarkerArray::default()).is_none());
    }

    #[test]
    fn only_gif_is_written_and_nothing_partial_is_left() {
        let dir = tempfile::tempdir().unwrap();
        let e = write_gif(Vec::new(), &dir.path().join("a.mp4")).unwrap_err();
        assert!(matches!(e, RenderError::Format(_)));
        let unwritable = dir.path().join("no/such/a.gif");
        let e = write_gif(Vec::new(), &unwritable).unwrap_err().to_string();
        assert!(e.contains("no/such"), "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
