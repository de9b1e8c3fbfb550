//! The sim's camera: a lander's picture as Gymnasium's `render_mode="rgb_array"` draws it
//! ([`crate::render::draw`], 600 × 400), as a PNG in a `sensor_msgs/CompressedImage`. The
//! node publishes it on `<ns>/image/compressed` (image_transport's name for the compressed
//! stream of `<ns>/image`) for viewers (rqt_image_view, Foxglove) and answers
//! `<ns>/render` with it: what `lander_gym`'s `render()` returns.
//!
//! PNG, not a raw `sensor_msgs/Image`: a raw frame is 720 kB, which RustDDS splits into
//! fragments that Fast DDS readers never reassemble (nothing above one ~64 kB datagram
//! arrives), while the PNG of these flat colours is a few kB.
use crate::render::{draw, indexed, HEIGHT, PALETTE, WIDTH};
use crate::ros::graph::msgs::{CompressedImage, Header, RenderResponse, Time};
use crate::ros::sim::session::Picture;

/// The images' format, as `sensor_msgs/CompressedImage` names it.
pub const FORMAT: &str = "png";
/// The images' frame id: the camera has no place in a TF tree, it sees the whole scene.
pub const FRAME: &str = "camera";

/// `picture` as a PNG image stamped `stamp`: 8-bit indexed colour in Gymnasium's few
/// colours ([`PALETTE`]), which encodes and decodes 3× faster than RGBA.
pub fn image(picture: &Picture, stamp: Time) -> CompressedImage {
    let pixels = indexed(&draw(&picture.scene, &picture.flames));
    let mut data = Vec::new();
    let mut encoder = png::Encoder::new(&mut data, WIDTH.into(), HEIGHT.into());
    encoder.set_color(png::ColorType::Indexed);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_palette(PALETTE.concat());
    encoder
        .write_header()
        .and_then(|mut w| w.write_image_data(&pixels))
        .expect("a 600 × 400 indexed picture encodes into memory");
    CompressedImage {
        header: Header {
            stamp,
            frame_id: FRAME.into(),
        },
        format: FORMAT.into(),
        data,
    }
}

/// The render service's answer: `picture` and which state it shows.
pub fn render_response(picture: &Picture, stamp: Time) -> RenderResponse {
    RenderResponse {
        episode: picture.key.0,
        step: picture.key.1,
        image: image(picture, stamp),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::sim::session::SimSession;
    use crate::sim::LanderConfig;

    /// The PNG decodes to the frame `lander render` draws, and stays far below one datagram
    /// (what a Fast DDS reader can take from RustDDS), engines firing or not.
    #[test]
    fn the_image_is_the_rendered_frame_as_a_small_png() {
        let mut session = SimSession::new(LanderConfig::default(), 4).unwrap();
        for step in 0..3 {
            let picture = session.picture((0, 0));
            let m = image(&picture, Time::default());
            assert_eq!(m.format, "png");
            assert!(m.data.len() < 32_000, "{} bytes", m.data.len());
            let decoded = tiny_skia::Pixmap::decode_png(&m.data).unwrap();
            assert_eq!((decoded.width(), decoded.height()), (600, 400));
            assert!(decoded.data() == draw(&picture.scene, &picture.flames).data());
            let cmd = crate::ros::graph::msgs::ThrustCommand {
                episode: session.current().episode,
                step,
                action: 2,
                throttle: [0.0; 2],
            };
            session.command_lock_step(&cmd).unwrap();
        }
    }
}
