//! Test inputs shared by the plots' tests: a demo heatmap, bar chart and scatter plot.

use super::{BarChart, HeatmapPlot, Marker, Outline, Scatter};

pub(super) fn demo_values(nx: usize, ny: usize) -> Vec<f64> {
    (0..nx * ny)
        .map(|k| {
            let (ix, iy) = ((k % nx) as f64, (k / nx) as f64);
            if ix < 2.0 && iy < 2.0 {
                f64::NAN
            } else {
                ((ix * 0.37).sin() * (iy * 0.23).cos() + 1.0) / 2.0
            }
        })
        .collect()
}

pub(super) fn demo_heatmap<'a>(
    values: &'a [f64],
    nx: usize,
    ny: usize,
    title: &str,
) -> HeatmapPlot<'a> {
    HeatmapPlot {
        title: title.to_string(),
        x_range: [-0.5, 3.0],
        y_range: [-1.7, 1.7],
        nx,
        ny,
        values,
        vmin: 0.0,
        vmax: 1.0,
        colorbar_label: "TC-reachability".to_string(),
        nan_label: "no data",
        outlines: vec![Outline {
            points: vec![(-0.04, -0.47), (2.16, -0.47), (2.16, 0.47), (-0.04, 0.47)],
            label: Some("bed".to_string()),
            color: [255, 255, 255],
        }],
        markers: vec![
            Marker {
                x: 0.9,
                y: -0.85,
                yaw: std::f64::consts::FRAC_PI_2,
                label: "config 1".to_string(),
            },
            Marker {
                x: 1.8,
                y: 0.9,
                yaw: -2.5,
                label: "config 2".to_string(),
            },
        ],
    }
}

pub(super) fn pixel(buf: &[u8], size: (u32, u32), x: u32, y: u32) -> [u8; 3] {
    let i = ((y * size.0 + x) * 3) as usize;
    [buf[i], buf[i + 1], buf[i + 2]]
}

pub(super) fn demo_bars() -> BarChart {
    let groups: Vec<String> = [
        "shaving",
        "feeding",
        "bathing",
        "scratching knee left",
        "cleaning arms",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let series: Vec<String> = [
        "TOC",
        "IK search",
        "capability map",
        "capability map + collision",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let values = vec![
        vec![0.98, 0.85, 0.40, 0.62],
        vec![1.00, 0.97, 0.55, 0.80],
        vec![0.91, 0.70, 0.33, 0.50],
        vec![0.88, 0.88, 0.10, 0.45],
        vec![0.76, 0.41, 0.05, 0.30],
    ];
    let errors = vec![
        vec![0.03, 0.10, 0.25, 0.2],
        vec![0.0, 0.05, 0.3, 0.1],
        vec![0.08, 0.2, 0.3, 0.3],
        vec![0.1, 0.1, 0.1, 0.2],
        vec![0.2, 0.3, 0.1, 0.25],
    ];
    let significant = values
        .iter()
        .map(|r| {
            r.iter()
                .enumerate()
                .map(|(k, v)| k > 0 && (r[0] - v) > 0.1)
                .collect()
        })
        .collect();
    BarChart {
        title: "Success rate, robotic bed (200 Monte-Carlo samples)".to_string(),
        y_label: "success rate".to_string(),
        groups,
        series,
        values,
        errors,
        significant,
        significance_note: Some("p < 0.01 vs TOC (rank-sum test)".to_string()),
    }
}

pub(super) fn demo_scatter() -> Scatter {
    let points: Vec<(f64, f64)> = (0..25)
        .map(|i| (i as f64 * 0.02, 0.9 - (i as f64 * 0.02).powi(2) * 2.0))
        .collect();
    Scatter {
        title: "Success vs localisation noise".to_string(),
        x_label: "position noise std [m]".to_string(),
        y_label: "success rate".to_string(),
        y_err: Some(points.iter().map(|p| 0.02 + p.0 * 0.2).collect()),
        points,
    }
}
