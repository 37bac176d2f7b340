//! The colour scale drawn as a picture: a horizontal bar through the colormap with its tick
//! values, under a title naming the field, the colormap and the scale (linear or log). Logged
//! as an image next to every particle view and map, and again whenever the range changes.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::colormap::{ColorScale, Colormap};
use super::scales;

/// Width and height of the legend image (pixels): about the width of a particle view in the
/// default layouts at 1280 x 800, so that it is drawn near 1:1.
pub const LEGEND_SIZE: (u32, u32) = (520, 60);

/// Width and height of the legend under a density map (pixels): narrower, since it is drawn at
/// the width of the map (256 pixels by default), and with relatively larger text.
pub const MAP_LEGEND_SIZE: (u32, u32) = (300, 52);

/// Background and text colours, close to the viewer's dark theme.
const BACKGROUND: [u8; 3] = [18, 18, 20];
const TEXT: RGBColor = RGBColor(225, 225, 225);

/// Left and right margins of the bar (pixels).
const BAR_MARGIN: u32 = 20;

/// Rows of the layout as fractions of the height (dimensionless): the bar's top and bottom, and
/// the title and tick font sizes.
const BAR_TOP: f64 = 0.37;
const BAR_BOTTOM: f64 = 0.63;
const TITLE_FONT: f64 = 0.25;
const TICK_FONT: f64 = 0.22;

/// Registers the embedded DejaVu Sans as plotters' "sans-serif" (once).
fn register_font() -> Result<(), String> {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok { Ok(()) } else { Err("the embedded font does not load".to_owned()) }
}

/// The legend of `scale` as RGB bytes of `size` (width, height; e.g. [`LEGEND_SIZE`]), row by
/// row from the top.
pub fn render(title: &str, scale: &ColorScale, colormap: &Colormap, size: (u32, u32)) -> Result<Vec<u8>, String> {
    register_font()?;
    let (w, h) = size;
    if w <= 2 * BAR_MARGIN + 1 || h < 20 {
        return Err(format!("a legend of {w} x {h} pixels is too small"));
    }
    let (bar_top, bar_bottom) = ((BAR_TOP * f64::from(h)) as u32, (BAR_BOTTOM * f64::from(h)) as u32);
    let (title_px, tick_px) = (TITLE_FONT * f64::from(h), TICK_FONT * f64::from(h));
    let mut buf: Vec<u8> = BACKGROUND.iter().copied().cycle().take((w * h * 3) as usize).collect();
    let (x0, x1) = (BAR_MARGIN, w - BAR_MARGIN);
    for y in bar_top..bar_bottom {
        for x in x0..x1 {
            let t = f64::from(x - x0) / f64::from(x1 - x0 - 1);
            let at = ((y * w + x) * 3) as usize;
            buf[at..at + 3].copy_from_slice(&colormap.rgb(t));
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        let fail = |e: DrawingAreaErrorKind<_>| format!("drawing the legend: {e:?}");
        let title_style = ("sans-serif", title_px).into_font().color(&TEXT);
        root.draw(&Text::new(title.to_owned(), (BAR_MARGIN as i32, 3), title_style)).map_err(fail)?;
        let tick_style = ("sans-serif", tick_px).into_font().color(&TEXT).pos(Pos::new(HPos::Center, VPos::Top));
        let span = f64::from(x1 - x0 - 1);
        for v in scales::ticks(scale.min, scale.max, 5, scale.log) {
            let x = (f64::from(x0) + scale.unit(v) * span).round() as i32;
            let (top, bottom) = (bar_bottom as i32, bar_bottom as i32 + 4);
            root.draw(&PathElement::new(vec![(x, top), (x, bottom)], TEXT)).map_err(fail)?;
            root.draw(&Text::new(scales::label(v), (x, bottom + 1), tick_style.clone())).map_err(fail)?;
        }
        root.present().map_err(|e| format!("drawing the legend: {e:?}"))?;
    }
    Ok(buf)
}

/// `pixels` (RGB, or RGBA with `alpha`, row by row from the top) as a PNG file: the legends and
/// maps are smooth pictures that compress 5-20x, which keeps them a small part of a recording.
pub fn encode_png(pixels: &[u8], width: u32, height: u32, alpha: bool) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(if alpha { png::ColorType::Rgba } else { png::ColorType::Rgb });
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let fail = |e: png::EncodingError| format!("encoding a PNG: {e}");
    let mut writer = encoder.write_header().map_err(fail)?;
    writer.write_image_data(pixels).map_err(fail)?;
    writer.finish().map_err(fail)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legend_has_the_colormap_and_text() {
        let map = Colormap::viridis();
        let scale = ColorScale { min: 0.01, max: 10.0, log: true };
        let img = render("density (viridis, log)", &scale, &map, LEGEND_SIZE).expect("legend");
        let (w, h) = LEGEND_SIZE;
        let (bar_top, bar_bottom) = ((BAR_TOP * f64::from(h)) as u32, (BAR_BOTTOM * f64::from(h)) as u32);
        assert_eq!(img.len(), (w * h * 3) as usize);
        let px = |x: u32, y: u32| -> [u8; 3] {
            let at = ((y * w + x) * 3) as usize;
            [img[at], img[at + 1], img[at + 2]]
        };
        let mid = (bar_top + bar_bottom) / 2;
        assert_eq!(px(BAR_MARGIN, mid), map.rgb(0.0));
        assert_eq!(px(w - BAR_MARGIN - 1, mid), map.rgb(1.0));
        // Text was drawn: some light pixels in the title row and under the bar.
        let light = |y0: u32, y1: u32| {
            (y0..y1).flat_map(|y| (0..w).map(move |x| (x, y))).filter(|&(x, y)| px(x, y)[0] > 150).count()
        };
        assert!(light(0, bar_top) > 50, "title");
        assert!(light(bar_bottom + 2, h) > 50, "tick labels");
        let png = encode_png(&img, w, h, false).expect("png");
        assert_eq!(&png[1..4], b"PNG");
        assert!(png.len() * 4 < img.len(), "{} bytes for {} pixels", png.len(), w * h);
        assert!(encode_png(&img, w, h + 1, false).is_err());
        assert!(render("x", &scale, &map, MAP_LEGEND_SIZE).is_ok());
        assert!(render("x", &scale, &map, (30, 10)).is_err());
    }
}
