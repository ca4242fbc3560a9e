//! The Design view's campaign: the lifts of every design point and replicate on a worker thread, their
//! events, and the runs table.

use super::*;

impl DesignView {
    /// Whether a campaign is running.
    pub fn running(&self) -> bool {
        self.job.as_ref().is_some_and(Job::running)
    }

    /// Takes the campaign's events.
    pub(super) fn take_events(&mut self) {
        let Some(job) = &self.job else { return };
        let mut changed = false;
        for e in job.drain() {
            match e {
                DesignEvent::Started(i, r) => self.running.push((i, r)),
                DesignEvent::Finished(row) => {
                    self.running.retain(|x| *x != (row.index, row.replicate));
                    let rows = &mut self.campaign_rows;
                    rows.retain(|r| !(r.index == row.index && r.replicate == row.replicate));
                    rows.push(row);
                    rows.sort_by_key(|r| (r.index, r.replicate));
                    changed = true;
                }
                DesignEvent::Done(r) => {
                    self.running.clear();
                    self.campaign_message = r.err();
                }
            }
        }
        let finished = !job.running();
        if changed {
            self.runs = rows_dataset(&self.factor_names(), &self.campaign_rows);
            self.reanalyse();
        }
        if finished {
            self.job = None;
        }
    }

    /// Runs the design on the app's preset: the preset (and its template file, if it has one) is
    /// written beside the design into the campaign folder, so that the folder is the whole campaign and
    /// `repose doe --design DIR/design.toml --resume` carries it on.
    pub(super) fn start(
        &mut self,
        design_text: &str,
        preset: &LoadedPreset,
        ctx: Option<egui::Context>,
    ) {
        let path = self.out.join("design.toml");
        let text = design_text.to_string();
        let out = self.out.clone();
        let preset = preset.clone();
        self.campaign_rows.clear();
        self.runs = Dataset::default();
        self.analysis = None;
        self.solution = None;
        self.rows_source = format!("this campaign ({})", out.display());
        self.campaign_message = None;
        self.job = Some(Job::spawn("repose-campaign", ctx, move |jc| {
            let result = (|| -> Result<(), String> {
                std::fs::create_dir_all(&out).map_err(|e| e.to_string())?;
                write_base_preset(&preset, &out)?;
                let mut d: DesignFile = toml::from_str(&text).map_err(|e| e.to_string())?;
                d.base_preset = BASE_PRESET_FILE.to_string();
                let body = toml::to_string(&d).map_err(|e| e.to_string())?;
                crate::fsutil::atomic_write(&path, body.as_bytes()).map_err(|e| e.to_string())?;
                let c = Campaign::load(&path).map_err(|e| e.to_string())?;
                // A campaign run again carries on: the runs it already has are shown first.
                for r in read_rows(&out.join("runs.csv"), &c).map_err(|e| e.to_string())? {
                    jc.send(DesignEvent::Finished(r));
                }
                let threads = std::thread::available_parallelism()
                    .map(|n| n.get())
                    .unwrap_or(1);
                let jobs = threads.saturating_sub(1).max(1);
                run_campaign(&c, &out, jobs, 1, true, None, Some(&jc.cancel), &|e| {
                    match e {
                        CampaignEvent::Started(run) => {
                            jc.send(DesignEvent::Started(run.point, run.replicate))
                        }
                        CampaignEvent::Finished(r) => jc.send(DesignEvent::Finished(r)),
                        // The campaign's final error says how many failed and why.
                        CampaignEvent::Failed { .. } => true,
                    };
                })
                .map(|_| ())
                .map_err(|e| match e {
                    CampaignError::Stopped { finished, total } => format!(
                        "stopped on request with {finished} of {total} runs finished; they are kept in {}, and Run campaign carries on from them",
                        out.join("runs.csv").display()
                    ),
                    other => other.to_string(),
                })
            })();
            jc.send(DesignEvent::Done(result));
        }));
    }

    /// The runs on screen, one row each.
    pub(super) fn runs_table(&self, ui: &mut egui::Ui, d: &DesignFile) {
        egui::Grid::new("runs").striped(true).show(ui, |ui| {
            ui.label("run");
            ui.label("rep");
            for f in &d.factors {
                ui.label(&f.name);
            }
            ui.label("θ (°)");
            ui.label("error (%)");
            ui.end_row();
            let runs = &self.runs;
            for i in 0..runs.len() {
                ui.label(runs.point_of(i).to_string());
                ui.label(runs.replicate_of(i).to_string());
                for f in &d.factors {
                    let v = runs.column(&f.name).map_or(f64::NAN, |c| c[i]);
                    ui.label(format!("{v}"));
                }
                let angle = runs.response[i];
                ui.label(format!("{angle:.2}"));
                ui.label(format!(
                    "{:.2}",
                    (angle - d.target_angle_deg).abs() / d.target_angle_deg * 100.0
                ));
                ui.end_row();
            }
        });
    }
}

/// Writes `preset` as the campaign's base preset into `dir`, with its template file beside it when the
/// template is a file (a built-in one needs none).
fn write_base_preset(preset: &LoadedPreset, dir: &Path) -> Result<(), String> {
    let text = toml::to_string_pretty(&preset.preset).map_err(|e| e.to_string())?;
    crate::fsutil::atomic_write(&dir.join(BASE_PRESET_FILE), text.as_bytes())
        .map_err(|e| e.to_string())?;
    let name = &preset.preset.particles.template;
    if let Some(file) = TemplateFile::locate(name, preset.dir.as_deref()) {
        let body = std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?;
        crate::fsutil::atomic_write(&dir.join(format!("{name}.toml")), &body)
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}
