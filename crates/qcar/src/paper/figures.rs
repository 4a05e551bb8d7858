//! The paper's five figures as plots (SVG, PNG) and CSV tables of their cycles.

use std::path::{Path, PathBuf};

use crate::error::Result;
use damper::rig::RigSample;

use super::{Case, Figures};
use crate::rig::loop_charts;
use qcar_core::formats::atomic;
use qcar_core::formats::files::Files;
use qcar_plot::{Chart, Series};

fn window(c: &Case) -> (String, Vec<&RigSample>) {
    (c.label.clone(), c.cycle.iter().collect())
}

/// Writes the five figures to `dir` as SVG, PNG and CSV (`fig2a.svg`, …); returns the files.
pub fn write_all(files: &Files, dir: &Path, f: &Figures) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let mut figure = |name: &str, charts: Vec<Chart>, cases: &[&Case], param: &str| -> Result<()> {
        for ext in ["svg", "png"] {
            let p = dir.join(format!("{name}.{ext}"));
            qcar_plot::write_figure(files, &p, &charts, (720, 540))?;
            written.push(p);
        }
        let p = dir.join(format!("{name}.csv"));
        write_cases_csv(files, &p, cases, param)?;
        written.push(p);
        Ok(())
    };

    let titled = |mut charts: Vec<Chart>, title: &str| {
        for c in &mut charts {
            c.title = format!("{title}: {}", c.title.to_lowercase());
        }
        charts
    };
    let fx_only = |charts: Vec<Chart>| charts.into_iter().take(1).collect::<Vec<_>>();
    let fv_only = |charts: Vec<Chart>| charts.into_iter().skip(1).collect::<Vec<_>>();

    let w2a: Vec<_> = f.fig2a.iter().map(window).collect();
    figure(
        "fig2a",
        titled(fx_only(loop_charts(&w2a)), "Fig. 2a, f = 2 Hz, pk = 2 bar"),
        &f.fig2a.iter().collect::<Vec<_>>(),
        "amplitude_m",
    )?;
    let w2b: Vec<_> = f.fig2b.iter().map(window).collect();
    figure(
        "fig2b",
        titled(fx_only(loop_charts(&w2b)), "Fig. 2b, a = 2 cm, pk = 2 bar"),
        &f.fig2b.iter().collect::<Vec<_>>(),
        "frequency_hz",
    )?;
    figure("fig3", fig3_charts(&f.fig3), &[&f.fig3], "none")?;
    let w4a: Vec<_> = f.fig4a.iter().map(window).collect();
    figure(
        "fig4a",
        titled(
            fv_only(loop_charts(&w4a)),
            "Fig. 4a, a = 5 cm, f = 2 Hz, δ0 = 0.1",
        ),
        &f.fig4a.iter().collect::<Vec<_>>(),
        "pk_pa",
    )?;
    let w4b: Vec<_> = f.fig4b.iter().map(window).collect();
    figure(
        "fig4b",
        titled(
            fv_only(loop_charts(&w4b)),
            "Fig. 4b, a = 5 cm, f = 2 Hz, pk = 2 bar",
        ),
        &f.fig4b.iter().collect::<Vec<_>>(),
        "delta0",
    )?;
    Ok(written)
}

fn fig3_charts(c: &Case) -> Vec<Chart> {
    let t0 = c.cycle[0].t;
    let series = |label: &str, i: usize| Series {
        label: label.into(),
        points: c
            .cycle
            .iter()
            .map(|s| (s.t - t0, s.states[i] / 1e5))
            .collect(),
        markers: false,
        color: None,
    };
    vec![
        Chart {
            title: "Fig. 3: chamber pressures, a = 5 cm, f = 2 Hz, pk = 2 bar".into(),
            x_label: format!("time in the steady-state cycle t − {t0} s [s]"),
            y_label: "absolute pressure [bar]".into(),
            series: vec![series("p_A", 0), series("p_B", 1), series("p_C", 2)],
        },
        Chart {
            title: "Fig. 3: piston velocity".into(),
            x_label: format!("time in the steady-state cycle t − {t0} s [s]"),
            y_label: "stroke velocity v [m/s] (+ rebound)".into(),
            series: vec![Series {
                label: "v".into(),
                points: c.cycle.iter().map(|s| (s.t - t0, s.v)).collect(),
                markers: false,
                color: None,
            }],
        },
    ]
}

fn write_cases_csv(files: &Files, path: &Path, cases: &[&Case], param: &str) -> Result<()> {
    let header = [
        param, "t_s", "x_m", "v_m_s", "force_n", "p_a_pa", "p_b_pa", "p_c_pa",
    ];
    let rows: Vec<Vec<f64>> = cases
        .iter()
        .flat_map(|c| {
            c.cycle.iter().map(|s| {
                vec![
                    c.param,
                    s.t,
                    s.x,
                    s.v,
                    s.force,
                    s.states[0],
                    s.states[1],
                    s.states[2],
                ]
            })
        })
        .collect();
    Ok(atomic::write_csv(
        files,
        path,
        &header,
        rows.iter().map(Vec::as_slice),
    )?)
}
