//! The legend of every figure, drawn in its own column right of the data
//! (plotters' own legend lies inside the plotting area, over the curves), one
//! entry per distinct label.

use super::plots::{LEGEND_WIDTH, SIZE, plot_error};
use plotters::coord::Shift;
use plotters::prelude::*;

/// How an entry's sample is drawn.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Mark {
    /// A line in this style.
    Line(ShapeStyle),
    /// A dashed line in this style.
    Dashed(ShapeStyle),
    /// A dot in this style.
    Dot(ShapeStyle),
}

/// The entries of a figure's legend, in the order first added.
#[derive(Debug, Default)]
pub(crate) struct Legend(Vec<(String, Mark)>);

/// Height of one entry and the legend's font size, pixels.
const ROW: i32 = 20;
const FONT: u32 = 12;

impl Legend {
    /// Adds an entry, unless one with the same label is there already.
    pub fn add(&mut self, label: impl Into<String>, mark: Mark) {
        let label = label.into();
        if !self.0.iter().any(|(l, _)| *l == label) {
            self.0.push((label, mark));
        }
    }

    /// Draws the legend in the column right of the data of a [`SIZE`]
    /// figure and writes the file.
    pub fn finish(&self, root: &DrawingArea<SVGBackend<'_>, Shift>) -> anyhow::Result<()> {
        if !self.0.is_empty() {
            let (x0, y0) = ((SIZE.0 - LEGEND_WIDTH) as i32 + 10, 50);
            let bottom = y0 + ROW * self.0.len() as i32 + 10;
            let right = SIZE.0 as i32 - 10;
            root.draw(&Rectangle::new([(x0, y0), (right, bottom)], WHITE.filled()))
                .map_err(plot_error)?;
            root.draw(&Rectangle::new([(x0, y0), (right, bottom)], BLACK))
                .map_err(plot_error)?;
            for (i, (label, mark)) in self.0.iter().enumerate() {
                let y = y0 + 15 + ROW * i as i32;
                let (a, b) = ((x0 + 8, y), (x0 + 32, y));
                match *mark {
                    Mark::Line(style) => root.draw(&PathElement::new(vec![a, b], style)),
                    Mark::Dashed(style) => (0..3).try_for_each(|k| {
                        let x = a.0 + 10 * k;
                        root.draw(&PathElement::new(vec![(x, y), (x + 6, y)], style))
                    }),
                    Mark::Dot(style) => root.draw(&Circle::new((x0 + 20, y), 5, style)),
                }
                .map_err(plot_error)?;
                let font = ("sans-serif", FONT).into_font().into_text_style(root).pos(
                    plotters::style::text_anchor::Pos::new(
                        plotters::style::text_anchor::HPos::Left,
                        plotters::style::text_anchor::VPos::Center,
                    ),
                );
                root.draw(&Text::new(label.as_str(), (x0 + 40, y), font))
                    .map_err(plot_error)?;
            }
        }
        root.present().map_err(plot_error)
    }
}
