//! `casimir render`: a small known configuration drawn to PNG, decoded with
//! the `png` crate, has the expected colours at known pixels. Where things
//! are follows the layout documented in `src/output/render.rs` (box corner
//! (0, Ly) at pixel (20, 44), `--size` pixels for the longer side, the
//! colour bar 30 pixels right of the box and 24 wide), and the expected
//! colours are viridis' published values (matplotlib's `viridis` at 0,
//! 0.5 and 1: #440154, #21918c, #fde725), the renderer's grey (128) for
//! intruders and white inside the box.

use std::path::Path;
use std::process::Command;

/// Writes one frame of a 10 × 10 d box: grains at known places and speeds
/// (√(e0/m)), one of them across the left edge, and an intruder.
fn write_frame(path: &Path) {
    let lines = [
        "Ar 2.5 7.5 0.0 0.0 0.0 0.0 0.5 grain",  // speed 0
        "Ar 7.5 7.5 0.0 0.6 0.8 0.0 0.5 grain",  // speed 1 = vmax/2
        "Ar 7.5 2.5 0.0 -3.0 0.0 0.0 0.5 grain", // speed 3 > vmax
        "Ar 0.1 5.0 0.0 0.0 0.0 0.0 0.5 grain",  // crosses x = 0
        "Xe 2.5 2.5 0.0 0.0 0.0 0.0 1.5 intruder",
    ];
    let text = format!(
        "{}\nLattice=\"10.0 0.0 0.0 0.0 10.0 0.0 0.0 0.0 1.0\" \
         Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:kind:S:1 Time=3.5 pbc=\"T T F\"\n{}\n",
        lines.len(),
        lines.join("\n")
    );
    // Two frames, so that a movie has something to show.
    std::fs::write(path, format!("{text}{text}")).unwrap();
}

fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The pixel (column, row) whose centre is at (x, y) d of the box, at
/// 20 pixels per d (`--size 200` for a 10 d box).
fn at(x: f64, y: f64) -> (u32, u32) {
    let (left, top, scale, ly) = (20.0, 44.0, 20.0, 10.0);
    (
        (left + x * scale - 0.5).round() as u32,
        (top + (ly - y) * scale - 0.5).round() as u32,
    )
}

fn near(c: [u8; 3], want: [u8; 3], tol: u8, what: &str) {
    let ok = c.iter().zip(&want).all(|(a, b)| a.abs_diff(*b) <= tol);
    assert!(ok, "{what}: {c:?}, expected {want:?} ± {tol}");
}

#[test]
fn known_configuration_has_known_pixel_colours() {
    let tmp = tempfile::tempdir().unwrap();
    let snap = tmp.path().join("s.extxyz");
    write_frame(&snap);
    let png_path = tmp.path().join("s.png");
    let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args([
            "render",
            snap.to_str().unwrap(),
            "--size",
            "200",
            "--vmax",
            "2",
        ])
        .arg("--out")
        .arg(&png_path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h, rgb) = decode(&png_path);
    // 20 + 200 + 30 + 24 + 120 columns, 44 + 200 + 20 rows.
    assert_eq!((w, h), (394, 264));
    let px = |(x, y): (u32, u32)| -> [u8; 3] {
        let i = 3 * (y * w + x) as usize;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    };
    let (v0, v_half, v1) = ([0x44, 0x01, 0x54], [0x21, 0x91, 0x8c], [0xfd, 0xe7, 0x25]);
    // Disk centres and points 0.4 d from them (inside the radius 0.5).
    for (x, y) in [(2.5, 7.5), (2.9, 7.5), (2.5, 7.1)] {
        near(px(at(x, y)), v0, 0, "grain at rest");
    }
    near(px(at(7.5, 7.5)), v_half, 2, "grain at vmax/2");
    near(px(at(7.5, 2.5)), v1, 0, "grain above vmax (clamped)");
    near(px(at(7.9, 2.5)), v1, 0, "grain above vmax, off centre");
    // Across the edge: the grain at x = 0.1 shows at the left edge and its
    // image (x = 10.1) at the right edge.
    near(px(at(0.1, 5.0)), v0, 0, "edge grain");
    near(px(at(9.9, 5.0)), v0, 0, "edge grain's periodic image");
    // The intruder (radius 1.5 d) is grey, beyond its edge is background.
    near(px(at(2.5, 2.5)), [128, 128, 128], 0, "intruder centre");
    near(
        px(at(3.8, 2.5)),
        [128, 128, 128],
        0,
        "inside the intruder's edge",
    );
    near(
        px(at(4.2, 2.5)),
        [255, 255, 255],
        0,
        "just outside the intruder",
    );
    near(px(at(5.0, 5.0)), [255, 255, 255], 0, "empty box");
    near(
        px(at(2.5, 8.2)),
        [255, 255, 255],
        0,
        "beyond a grain's radius",
    );
    // The outline, one pixel outside the box, and the margin.
    near(px((19, 144)), [0, 0, 0], 0, "outline");
    near(px((220, 144)), [0, 0, 0], 0, "outline right");
    near(px((10, 144)), [255, 255, 255], 0, "margin");
    // The colour bar (columns 250..274): the speed at a row's centre, from
    // vmax at the top row to 0 at the bottom one.
    near(px((262, 44)), v1, 2, "colour bar top");
    near(px((262, 243)), v0, 2, "colour bar bottom");
    near(px((262, 144)), v_half, 3, "colour bar middle");
}

/// A GIF movie holds one frame per snapshot frame; a folder gets one PNG each.
#[test]
fn movies_have_a_frame_per_snapshot() {
    let tmp = tempfile::tempdir().unwrap();
    let snap = tmp.path().join("s.extxyz");
    write_frame(&snap);
    let gif_path = tmp.path().join("m.gif");
    let dir = tmp.path().join("frames");
    for out in [&gif_path, &dir] {
        let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
            .args(["render", snap.to_str().unwrap(), "--size", "120", "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts
        .read_info(std::fs::File::open(&gif_path).unwrap())
        .unwrap();
    let mut frames = 0;
    while dec.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    assert_eq!(frames, 2);
    for k in 0..2 {
        assert!(dir.join(format!("frame_{k:06}.png")).is_file());
    }
}
