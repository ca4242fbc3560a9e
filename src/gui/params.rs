//! Parameters: the whole preset as an editable table, invalid values flagged in place.

use eframe::egui;

use super::workbench::{Workbench, WorkbenchView};
use crate::experiment::preset::fields::{Choice, FIELDS, Field, Kind, Section};
use crate::experiment::preset::{Preset, PresetError, TemplateFile};

/// State of the view (none beyond the app's preset).
#[derive(Default)]
pub struct ParamsView;

impl WorkbenchView for ParamsView {
    fn ui(&mut self, ui: &mut egui::Ui, wb: &mut Workbench) {
        show(wb, ui);
    }
}

/// Shows the view: one status line that is always there (so an error never moves the fields), then the
/// table, every value out of range flagged in its own row at once.
fn show(wb: &mut Workbench, ui: &mut egui::Ui) {
    let problems = wb.preset.problems("preset");
    let refused: Vec<&str> = problems
        .iter()
        .filter_map(|e| match e {
            PresetError::OutOfRange { key, .. } => Some(key.as_str()),
            _ => None,
        })
        .collect();
    let mut edited = false;
    let locked = wb.preset_text_unreadable();
    status_line(ui, &refused, wb.preset_error.as_ref());
    egui::ScrollArea::vertical().show(ui, |ui| {
        if locked {
            // Editing the table would write the last readable preset over the text being fixed.
            ui.colored_label(
                ui.visuals().warn_fg_color,
                "The preset text cannot be read, so this table shows the last readable preset, locked: fix the text in Presets.",
            );
        }
        ui.add_enabled_ui(!locked, |ui| {
        for section in Section::ALL {
            ui.heading(section.title());
            egui::Grid::new(section.title())
                .num_columns(4)
                .striped(true)
                .show(ui, |ui| {
                    if section == Section::Contact {
                        edited |= choices(ui, &mut wb.preset);
                    }
                    for field in FIELDS.iter().filter(|f| f.section == section) {
                        let bad = refused.contains(&field.key);
                        edited |= field_row(ui, &mut wb.preset, field, bad);
                    }
                });
        }
        ui.heading("Clump template");
        match TemplateFile::find(
            &wb.preset.particles.template,
            wb.state
                .preset_path
                .as_deref()
                .and_then(std::path::Path::parent),
        ) {
            Ok(t) => {
                ui.label(format!(
                    "{}: {} spheres, size {} mm at scale 1 (sizes {:.1}–{:.1} mm)",
                    t.name,
                    t.spheres.len(),
                    t.reference_size_m * 1e3,
                    wb.preset.particles.size_min_m * 1e3,
                    wb.preset.particles.size_max_m * 1e3
                ));
                template_picture(ui, &t);
            }
            Err(e) => {
                ui.colored_label(ui.visuals().error_fg_color, e.to_string());
            }
        }
        });
    });
    if edited {
        wb.preset_edited();
    }
}

/// The line above the table: how many values are refused and which, or that every value is allowed;
/// one line whatever it says.
fn status_line(ui: &mut egui::Ui, refused: &[&str], error: Option<&PresetError>) {
    let text = match (refused, error) {
        ([], None) => {
            ui.add(egui::Label::new(
                egui::RichText::new("Every value is within its range.").weak(),
            ));
            return;
        }
        ([], Some(e)) => e.to_string(),
        ([one], _) => format!(
            "1 value is out of range, marked in its row: {one}; no run starts until it is fixed"
        ),
        (many, _) => format!(
            "{} values are out of range, each marked in its row: {}; no run starts until they are fixed",
            many.len(),
            many.join(", ")
        ),
    };
    ui.add(
        egui::Label::new(egui::RichText::new(text).color(ui.visuals().error_fg_color)).truncate(),
    );
}

/// One row of the table (symbol, value, unit, key; in its last column the refusal, in red, when the value
/// is out of range, on the same line so that no row below moves); true when the value changed.
fn field_row(ui: &mut egui::Ui, preset: &mut Preset, field: &Field, bad: bool) -> bool {
    let label = ui
        .label(field.symbol)
        .on_hover_text(format!("{} (allowed: {})", field.help, field.allowed));
    let mut v = field.value(preset);
    let speed = (v.abs() * 0.01).max(1e-6);
    // Typed text is read when the field is left: a text that is not a number is kept to be named,
    // instead of the field silently going back to its value.
    let rejected = std::cell::RefCell::new(None::<String>);
    let parser = |s: &str| {
        let v = parse_number(s);
        if v.is_none() && !s.trim().is_empty() {
            *rejected.borrow_mut() = Some(s.trim().to_string());
        }
        v
    };
    let drag = match field.kind {
        Kind::Real => egui::DragValue::new(&mut v).speed(speed).max_decimals(6),
        Kind::Whole => egui::DragValue::new(&mut v)
            .speed(1.0)
            .range(0.0..=f64::MAX)
            .max_decimals(0),
    };
    let resp = ui
        .add(drag.custom_parser(parser).update_while_editing(false))
        .labelled_by(label.id)
        .on_hover_text(field.key);
    let changed = resp.changed();
    let not_a_number = ui.scope_id().with(("not a number", field.key));
    if let Some(text) = rejected.into_inner() {
        ui.data_mut(|d| d.insert_temp(not_a_number, text));
    }
    if changed {
        field.set(preset, v);
        ui.data_mut(|d| d.remove::<String>(not_a_number));
    }
    ui.label(field.unit);
    let error = ui.visuals().error_fg_color;
    let one_line =
        |text: egui::RichText| egui::Label::new(text).wrap_mode(egui::TextWrapMode::Extend);
    if let Some(text) = ui.data(|d| d.get_temp::<String>(not_a_number)) {
        ui.add(one_line(
            egui::RichText::new(format!(
                "“{text}” is not a number: {} keeps {}",
                field.key,
                field.value(preset)
            ))
            .color(error),
        ));
    } else if bad {
        ui.add(one_line(
            egui::RichText::new(format!(
                "{} = {} is out of range (allowed: {})",
                field.key,
                field.value(preset),
                field.allowed
            ))
            .color(error),
        ));
    } else {
        ui.add(one_line(egui::RichText::new(field.key).weak()));
    }
    ui.end_row();
    changed
}

/// A typed number: spaces ignored, the minus sign (U+2212) read as '-', exponents allowed.
fn parse_number(text: &str) -> Option<f64> {
    let clean: String = text
        .chars()
        .filter(|c| !c.is_whitespace())
        .map(|c| if c == '−' { '-' } else { c })
        .collect();
    clean.parse().ok()
}

/// The contact model's word choices and the limiter switch; true when one changed.
fn choices(ui: &mut egui::Ui, p: &mut Preset) -> bool {
    let mut changed = false;
    changed |= choice(
        ui,
        "variant",
        "contact.variant",
        "EDEM's documented Hertz–Mindlin + CDT, or the LIGGGHTS variant (relative ω, elastic force, R*)",
        &mut p.contact.variant,
    );
    changed |= choice(
        ui,
        "rolling model",
        "contact.rolling",
        "constant directional torque (the paper's), EPSD (type C, for comparison) or none",
        &mut p.contact.rolling,
    );
    changed |= choice(
        ui,
        "CDT lever arm",
        "contact.lever_arm",
        "R_i of Eq. 10: the variant's own, the sphere element's radius, the distance from the contact point to the clump's centre of mass (the paper's and EDEM's wording), or R*",
        &mut p.contact.lever_arm,
    );
    let l = ui.label("rolling limiter").on_hover_text(
        "the rolling torque never reverses a body's spin within one step (against CDT chatter at rest)",
    );
    changed |= ui
        .checkbox(&mut p.contact.rolling_limiter, "limit")
        .labelled_by(l.id)
        .changed();
    ui.label("");
    ui.label(egui::RichText::new("contact.rolling_limiter").weak());
    ui.end_row();
    changed
}

/// A combo box over every value of a word choice; true when it changed.
fn choice<C: Choice>(ui: &mut egui::Ui, label: &str, key: &str, help: &str, value: &mut C) -> bool {
    let mut changed = false;
    let l = ui.label(label).on_hover_text(help);
    egui::ComboBox::from_id_salt(key)
        .selected_text(value.name())
        .show_ui(ui, |ui| {
            for &o in C::ALL {
                changed |= ui.selectable_value(value, o, o.name()).changed();
            }
        })
        .response
        .labelled_by(l.id);
    ui.label("");
    ui.label(egui::RichText::new(key).weak());
    ui.end_row();
    changed
}

/// The template seen from the side, to scale.
fn template_picture(ui: &mut egui::Ui, t: &TemplateFile) {
    let (resp, painter) = ui.allocate_painter(egui::vec2(220.0, 160.0), egui::Sense::hover());
    let rect = resp.rect;
    painter.rect_filled(rect, 4.0, egui::Color32::from_gray(30));
    let (lo, hi) = t.clump().bounds();
    let scale = 0.8 * rect.width().min(rect.height()) / ((hi - lo).x.max((hi - lo).z) as f32);
    let mid = 0.5 * (lo + hi);
    let mut spheres = t.spheres.clone();
    spheres.sort_by(|a, b| a.center_m.y.total_cmp(&b.center_m.y));
    for s in spheres {
        let p = rect.center()
            + egui::vec2(
                ((s.center_m.x - mid.x) as f32) * scale,
                -((s.center_m.z - mid.z) as f32) * scale,
            );
        let shade = (120.0 + 100.0 * ((s.center_m.y - lo.y) / (hi - lo).y)) as u8;
        painter.circle_filled(
            p,
            s.radius_m as f32 * scale,
            egui::Color32::from_gray(shade),
        );
    }
}
