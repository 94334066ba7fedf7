//! Numbered callouts drawn over a screenshot (the guide's labelled picture of the editor): a
//! ring at each marked point and its number and text in a box beside it. Must not read files.

use plotters::prelude::*;

use crate::charts::{drawing, font, FONT};
use crate::picture::Picture;
use crate::table::Label;
use crate::Failure;

const INK: RGBColor = RGBColor(255, 200, 0);
const BOX: RGBColor = RGBColor(20, 20, 20);

pub fn draw(mut pic: Picture, labels: &[Label]) -> Result<Picture, Failure> {
    font()?;
    let (w, h) = (pic.width, pic.height);
    {
        let root = BitMapBackend::with_buffer(&mut pic.rgb, (w, h)).into_drawing_area();
        let style = (FONT, 20).into_font().color(&WHITE);
        for (i, l) in labels.iter().enumerate() {
            let text = format!("{}  {}", i + 1, l.text);
            let (tw, th) = root.estimate_text_size(&text, &style).map_err(drawing)?;
            let (tw, th) = (tw as i32 + 16, th as i32 + 10);
            // The box beside the point, on the side with room, kept inside the picture.
            let bx = if l.x + 24 + tw < w as i32 {
                l.x + 24
            } else {
                (l.x - 24 - tw).max(0)
            };
            let by = (l.y - th / 2).clamp(0, (h as i32 - th).max(0));
            let (cx, cy) = (bx + if bx > l.x { 0 } else { tw }, by + th / 2);
            root.draw(&PathElement::new(
                vec![(l.x, l.y), (cx, cy)],
                INK.stroke_width(3),
            ))
            .map_err(drawing)?;
            root.draw(&Circle::new((l.x, l.y), 12, INK.stroke_width(4)))
                .map_err(drawing)?;
            root.draw(&Rectangle::new(
                [(bx, by), (bx + tw, by + th)],
                BOX.mix(0.85).filled(),
            ))
            .map_err(drawing)?;
            root.draw(&Rectangle::new(
                [(bx, by), (bx + tw, by + th)],
                INK.stroke_width(2),
            ))
            .map_err(drawing)?;
            root.draw(&Text::new(text, (bx + 8, by + 5), style.clone()))
                .map_err(drawing)?;
        }
        root.present().map_err(drawing)?;
    }
    Ok(pic)
}
