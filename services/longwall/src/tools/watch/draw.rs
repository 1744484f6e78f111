//! The watch's screen, drawn from a [`FaceView`] and what the reader chose ([`Ui`]): a title
//! line, the face line (readings and plans along the face, Braille), a row per support around
//! the cursor, the recent faults, and the keys. Laid out for 80 × 24 and anything larger.

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Cell, Chart, Dataset, GraphType, Paragraph, Row, Table};

use super::view::{FaceView, Status};

/// The fewest supports a zoomed face line shows.
const MIN_ZOOM: usize = 8;
/// The fault list's height, lines (with its border).
const FAULT_LINES: u16 = 5;

/// What the reader chose: the support under the cursor, how many supports the face line spans,
/// and whether the screen is frozen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ui {
    pub cursor: usize,
    /// Supports the face line spans (the whole face when it is as large).
    pub span: usize,
    pub paused: bool,
}

impl Ui {
    pub fn new(supports: usize) -> Self {
        Self {
            cursor: 0,
            span: supports.max(1),
            paused: false,
        }
    }

    pub fn move_by(&mut self, supports: usize, by: isize) {
        let last = supports.saturating_sub(1) as isize;
        self.cursor = (self.cursor as isize + by).clamp(0, last) as usize;
    }

    pub fn zoom_in(&mut self) {
        self.span = (self.span / 2).max(MIN_ZOOM.min(self.span));
    }

    pub fn zoom_out(&mut self, supports: usize) {
        self.span = (self.span * 2).min(supports.max(1));
    }

    /// The supports `[first, first + len)` of a window of `len` around the cursor.
    fn window(&self, supports: usize, len: usize) -> (usize, usize) {
        let len = len.min(supports);
        let first = self
            .cursor
            .saturating_sub(len / 2)
            .min(supports.saturating_sub(len));
        (first, len)
    }
}

pub fn frame(f: &mut Frame, view: &FaceView, ui: &Ui) {
    let [title, chart, table, faults, keys] = Layout::vertical([
        Constraint::Length(2),
        Constraint::Length((f.area().height / 4).max(6)),
        Constraint::Min(3),
        Constraint::Length(FAULT_LINES),
        Constraint::Length(1),
    ])
    .areas(f.area());
    f.render_widget(Paragraph::new(title_lines(view, ui)), title);
    face_line(f, chart, view, ui);
    rows(f, table, view, ui);
    fault_list(f, faults, view);
    f.render_widget(
        Paragraph::new("↑↓ support  PgUp PgDn page  Home End  w worst  + - zoom  p pause  q quit")
            .style(Style::new().fg(Color::DarkGray)),
        keys,
    );
}

fn title_lines(view: &FaceView, ui: &Ui) -> Vec<Line<'static>> {
    let d = &view.description;
    let progress = match view.tick {
        Some(t) => format!(
            "tick {t} of {} ({:.1} %), t {:.1} s",
            d.ticks,
            100.0 * (t + 1) as f64 / d.ticks.max(1) as f64,
            view.t_s
        ),
        None => "waiting for the face's first tick".to_owned(),
    };
    let first = Line::from(vec![
        Span::styled(
            format!("longwall watch {}", view.face),
            Style::new().add_modifier(Modifier::BOLD),
        ),
        Span::raw(format!(": {} supports, {progress}", d.supports)),
    ]);
    let mut second = Vec::new();
    if let Some(r) = view.ticks_per_s() {
        second.push(Span::raw(format!(
            "{r:.0} ticks/s ({:.2}× real time); ",
            r * d.dt_control_s
        )));
    }
    let alarms = view.alarms();
    second.push(Span::styled(
        format!("{alarms} in alarm"),
        if alarms > 0 {
            Style::new().fg(Color::Red).add_modifier(Modifier::BOLD)
        } else {
            Style::new().fg(Color::Green)
        },
    ));
    second.push(Span::raw(format!(
        "; {} late or silent; {} ticks unseen",
        view.late_answers, view.ticks_skipped
    )));
    if ui.paused {
        second.push(Span::styled(
            "  PAUSED",
            Style::new().fg(Color::Yellow).add_modifier(Modifier::BOLD),
        ));
    }
    if let Some(end) = &view.ended {
        second = vec![Span::styled(
            format!("{end}; q quits"),
            Style::new().fg(Color::Cyan).add_modifier(Modifier::BOLD),
        )];
    }
    vec![first, Line::from(second)]
}

/// Readings and plans along the face, mm, over the span around the cursor; the cursor as a
/// vertical line.
fn face_line(f: &mut Frame, area: Rect, view: &FaceView, ui: &Ui) {
    let (first, len) = ui.window(view.rows.len(), ui.span);
    let points = |value: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        (first..first + len)
            .map(|j| (j as f64, value(j) * 1e3))
            .filter(|p| p.1.is_finite())
            .collect()
    };
    let reading = points(&|j| view.rows[j].position_m);
    let plan = points(&|j| view.rows[j].planned_m);
    let (lo, hi) = reading
        .iter()
        .chain(&plan)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    let (lo, hi) = if lo.is_finite() {
        let pad = ((hi - lo) * 0.1).max(1.0);
        (lo - pad, hi + pad)
    } else {
        (0.0, 1.0)
    };
    let cursor = [(ui.cursor as f64, lo), (ui.cursor as f64, hi)];
    let last = (first + len).saturating_sub(1) as f64;
    let chart = Chart::new(vec![
        Dataset::default()
            .name("plan")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(Color::DarkGray))
            .data(&plan),
        Dataset::default()
            .name("reading")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(Color::Cyan))
            .data(&reading),
        Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(Color::Yellow))
            .data(&cursor),
    ])
    .block(Block::bordered().title(format!(
        " face line, mm: supports {first}–{} ",
        first + len.saturating_sub(1)
    )))
    .x_axis(Axis::default().bounds([first as f64, last.max(first as f64 + 1.0)]))
    .y_axis(
        Axis::default()
            .bounds([lo, hi])
            .labels([format!("{lo:.0}"), format!("{hi:.0}")]),
    );
    f.render_widget(chart, area);
}

/// How far into its free angle a bend is, as a bar of five cells and a percentage.
fn bend_cell(bend_rad: Option<f64>, free_rad: Option<f64>) -> Cell<'static> {
    let (Some(b), Some(free)) = (bend_rad, free_rad) else {
        return Cell::from(bend_rad.map_or("–".to_owned(), |b| format!("{:+.3}°", b.to_degrees())));
    };
    let share = b.abs() / free;
    const EIGHTHS: [char; 8] = ['▏', '▎', '▍', '▌', '▋', '▊', '▉', '█'];
    let eighths = (share.min(1.0) * 40.0).round() as usize;
    let mut bar: String = "█".repeat(eighths / 8);
    if !eighths.is_multiple_of(8) {
        bar.push(EIGHTHS[eighths % 8 - 1]);
    }
    let colour = if share >= 1.0 {
        Color::Red
    } else if share >= 0.7 {
        Color::Yellow
    } else {
        Color::Green
    };
    Cell::from(format!("{bar:<5}{:>4.0}%", 100.0 * share)).style(Style::new().fg(colour))
}

fn status_style(s: Status) -> Style {
    match s {
        _ if s.is_alarm() => Style::new().fg(Color::Red).add_modifier(Modifier::BOLD),
        Status::Held | Status::Yielding | Status::Dragging | Status::Late => {
            Style::new().fg(Color::Yellow)
        }
        Status::Pushing | Status::Advancing => Style::new().fg(Color::Green),
        _ => Style::new(),
    }
}

fn rows(f: &mut Frame, area: Rect, view: &FaceView, ui: &Ui) {
    let shown = usize::from(area.height.saturating_sub(1));
    let (first, len) = ui.window(view.rows.len(), shown);
    let limit = view.description.chain().and_then(|c| c.drag_limit_n);
    let rated = view.rated_load_n();
    let mm = |x: f64| {
        if x.is_finite() {
            format!("{:+.1}", x * 1e3)
        } else {
            "–".to_owned()
        }
    };
    let body = (first..first + len).map(|j| {
        let r = &view.rows[j];
        let load = r.load_n.map_or(Cell::from("–"), |l| {
            let over = limit.or(rated).is_some_and(|lim| l.abs() > lim);
            Cell::from(format!("{:+.0}", l / 1e3)).style(if over {
                Style::new().fg(Color::Red).add_modifier(Modifier::BOLD)
            } else {
                Style::new()
            })
        });
        let row = Row::new(vec![
            Cell::from(format!("{j:>4}")),
            Cell::from(mm(r.position_m)),
            Cell::from(mm(r.planned_m)),
            Cell::from(mm(r.error_m())),
            bend_cell(r.bend_rad, view.free_angle_rad()),
            load,
            Cell::from(if r.restarts > 0 {
                format!("{} ↻{}", r.status.label(), r.restarts)
            } else {
                r.status.label().to_owned()
            })
            .style(status_style(r.status)),
        ]);
        if j == ui.cursor {
            row.style(Style::new().add_modifier(Modifier::REVERSED))
        } else {
            row
        }
    });
    let header = Row::new([
        "sup",
        "read mm",
        "plan mm",
        "err mm",
        "bend/free",
        "load kN",
        "status",
    ])
    .style(Style::new().add_modifier(Modifier::BOLD));
    let widths = [
        Constraint::Length(4),
        Constraint::Length(8),
        Constraint::Length(8),
        Constraint::Length(7),
        Constraint::Length(10),
        Constraint::Length(8),
        Constraint::Min(10),
    ];
    f.render_widget(Table::new(body, widths).header(header), area);
}

fn fault_list(f: &mut Frame, area: Rect, view: &FaceView) {
    let shown = usize::from(area.height.saturating_sub(2));
    let lines: Vec<Line> = if view.events.is_empty() {
        vec![Line::from("none").style(Style::new().fg(Color::DarkGray))]
    } else {
        view.events
            .iter()
            .take(shown)
            .map(|e| {
                Line::from(format!(
                    "{:>9.2} s  support {:>3}  {}",
                    e.t_s, e.support, e.text
                ))
            })
            .collect()
    };
    f.render_widget(
        Paragraph::new(lines).block(Block::bordered().title(" recent faults, newest first ")),
        area,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    use wire::messages::{ESTIMATE_ACTIVE, ESTIMATE_HOLDING};
    use wire::{ChainDescription, Estimate, FaceDescription, Header, Measurement};

    fn view(supports: usize, silent: usize) -> FaceView {
        let d = FaceDescription::new(supports, 1, 2, 0.001, 10_000).with_chain(ChainDescription {
            pan_length_m: 1.75,
            free_angle_rad: 1f64.to_radians(),
            stop_stiffness_n_m_per_rad: 5e8,
            rated_connector_load_n: Some(2e6),
            drag_limit_n: None,
        });
        let mut v = FaceView::new("demo", d);
        for (tick, wall) in [(100, 0.0), (400, 0.5)] {
            let slice: Vec<Measurement> = (0..supports)
                .map(|j| {
                    let header = Header::new(j, 1, 2, tick, tick as f64 * 1e-3);
                    let e = Estimate {
                        header,
                        z: [0.0; 4],
                        phi_hat: 0.0,
                        command_v: 0.0,
                        planned_m: 0.002 * j as f64,
                        reference_m: 0.0,
                        bend_rad: 0.6f64.to_radians(),
                        plan_time_s: 0.0,
                        flags: if j % 2 == 0 {
                            ESTIMATE_ACTIVE
                        } else {
                            ESTIMATE_HOLDING
                        },
                        reserved: 0,
                    };
                    let missed = if j == silent && tick == 400 { 250 } else { 0 };
                    Measurement::new(header, 0.002 * j as f64 - 0.0004, 0.0, missed, Some(e))
                })
                .collect();
            v.update(&slice, &[], wall);
        }
        v
    }

    fn screen(v: &FaceView, ui: &Ui, width: u16, height: u16) -> String {
        let mut terminal = Terminal::new(TestBackend::new(width, height)).expect("test backend");
        terminal.draw(|f| frame(f, v, ui)).expect("draw");
        let buffer = terminal.backend().buffer();
        (0..height)
            .map(|y| {
                (0..width)
                    .map(|x| buffer[(x, y)].symbol().to_owned())
                    .collect::<String>()
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn an_80_by_24_screen_shows_the_rows_around_the_cursor_and_a_restart() {
        let v = view(50, 21);
        let mut ui = Ui::new(50);
        ui.move_by(50, 20);
        let s = screen(&v, &ui, 80, 24);
        assert!(
            s.contains("longwall watch demo: 50 supports, tick 400 of 10000"),
            "{s}"
        );
        assert!(s.contains("600 ticks/s (0.60× real time)"), "{s}");
        for j in 16..=24 {
            assert!(
                s.contains(&format!("\n  {j} ")) || s.contains(&format!("  {j}  ")),
                "{j}: {s}"
            );
        }
        assert!(s.contains("RESTARTING"), "{s}");
        assert!(
            s.contains("support  21  RESTARTING (silent 250 ticks)"),
            "{s}"
        );
        assert!(s.contains("1 in alarm"), "{s}");
        assert!(s.contains("60%"), "{s}");
        assert!(!s.contains("  49 "), "{s}");
    }

    #[test]
    fn the_keys_move_the_cursor_and_zoom_within_the_face() {
        let mut ui = Ui::new(150);
        ui.move_by(150, -3);
        assert_eq!(ui.cursor, 0);
        ui.move_by(150, 1000);
        assert_eq!(ui.cursor, 149);
        for _ in 0..10 {
            ui.zoom_in();
        }
        assert_eq!(ui.span, MIN_ZOOM);
        assert_eq!(ui.window(150, ui.span), (142, 8));
        for _ in 0..10 {
            ui.zoom_out(150);
        }
        assert_eq!(ui.span, 150);
        let v = view(150, 200);
        let s = screen(&v, &ui, 100, 40);
        assert!(s.contains(" 149 "), "{s}");
        assert!(s.contains("supports 0–149"), "{s}");
    }

    #[test]
    fn an_ended_face_says_so() {
        let mut v = view(4, 9);
        v.plant_gone();
        let s = screen(&v, &Ui::new(4), 80, 24);
        assert!(
            s.contains("the face's plant is gone (at tick 400); q quits"),
            "{s}"
        );
    }
}
