//! Tuning benchmark of the jitter filter: synthetic hand streams with the noise reported for
//! optical hand trackers, residual jitter at rest and lag in motion for the 1€ filter against
//! an exponential moving average tuned to the same rest jitter.
//! Run: `cargo bench --bench filter_tuning` (prints markdown tables); `-- --csv FILE` also writes
//! every row as CSV (`docs/data/filter_tuning.csv`, the input of `tools/plots`).

use airpuppet::core::filter::{FilterMode, FilterParams, OneEuro};
use glam::{DVec3, Vec3};

/// Stream rate (Hz) and timestamp jitter (± seconds, uniform).
const RATE: f64 = 120.0;
const T_JITTER: f64 = 0.0005;
/// Noise standard deviation per axis at rest (mm), and its growth with speed (mm per m/s).
const SIGMA_REST: f64 = 0.5;
const SIGMA_PER_MPS: f64 = 1.0;
const SPEEDS: [f64; 3] = [0.25, 0.5, 1.0];
/// The rest jitter a default must not exceed (mm RMS, 3D): under a quarter of the raw noise and a
/// millimetre in the scene at the default gain of 6.
const JITTER_TARGET: f64 = 0.2;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn gauss(&mut self) -> f64 {
        let (u, v) = (self.next().max(1e-300), self.next());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A stream: times, true positions (mm), measured positions (mm), true speed (m/s).
struct Stream {
    t: Vec<f64>,
    truth: Vec<DVec3>,
    measured: Vec<Vec3>,
}

fn make_stream(seconds: f64, seed: u64, path: impl Fn(f64) -> (DVec3, f64)) -> Stream {
    let mut rng = Rng(seed);
    let n = (seconds * RATE) as usize;
    let mut s = Stream {
        t: Vec::with_capacity(n),
        truth: Vec::with_capacity(n),
        measured: Vec::with_capacity(n),
    };
    for i in 0..n {
        let t = i as f64 / RATE + (rng.next() - 0.5) * 2.0 * T_JITTER;
        let (p, speed) = path(t);
        let sigma = SIGMA_REST + SIGMA_PER_MPS * speed;
        let noise = DVec3::new(rng.gauss(), rng.gauss(), rng.gauss()) * sigma;
        s.t.push(t);
        s.truth.push(p);
        s.measured.push((p + noise).as_vec3());
    }
    s
}

fn run(params: FilterParams, s: &Stream) -> Vec<DVec3> {
    let mut f = OneEuro::new(params);
    s.t.iter()
        .zip(&s.measured)
        .map(|(t, x)| f.filter(*t, *x).as_dvec3())
        .collect()
}

const REST: DVec3 = DVec3::new(0.0, 250.0, 0.0);

/// RMS distance (mm) between output and truth at rest, after a 1 s settling time.
fn rest_jitter(params: FilterParams, rest: &Stream) -> f64 {
    let out = run(params, rest);
    let skip = RATE as usize;
    let sum: f64 = out[skip..]
        .iter()
        .zip(&rest.truth[skip..])
        .map(|(o, t)| (*o - *t).length_squared())
        .sum();
    (sum / (out.len() - skip) as f64).sqrt()
}

fn direction() -> DVec3 {
    DVec3::new(1.0, 0.3, -0.5).normalize()
}

/// Steady-state lag (ms) on a straight sweep at `v` m/s: along-track error / speed, after 0.5 s.
fn lag_ms(params: FilterParams, ramp: &Stream, v: f64) -> f64 {
    let out = run(params, ramp);
    let skip = (RATE * 0.5) as usize;
    let d = direction();
    let lag: f64 = out[skip..]
        .iter()
        .zip(&ramp.truth[skip..])
        .map(|(o, t)| (*t - *o).dot(d))
        .sum::<f64>()
        / (out.len() - skip) as f64;
    lag / (v * 1000.0) * 1000.0
}

/// Reaches: minimum-jerk moves of 250 mm in 0.5 s (peak 0.94 m/s) between 0.5 s holds, in
/// eight directions. Returns RMS and max error (mm) over the whole stream.
fn reach_errors(params: FilterParams, reach: &Stream) -> (f64, f64) {
    let out = run(params, reach);
    let errs: Vec<f64> = out
        .iter()
        .zip(&reach.truth)
        .map(|(o, t)| (*o - *t).length())
        .collect();
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    (rms, errs.iter().cloned().fold(0.0, f64::max))
}

fn reach_path(t: f64) -> (DVec3, f64) {
    let (move_s, hold_s, dist) = (0.5, 0.5, 250.0);
    let period = move_s + hold_s;
    let k = (t.max(0.0) / period).floor() as usize;
    let dir_of = |k: usize| {
        let a = k as f64 * 2.39996; // golden angle: eight different directions
        DVec3::new(a.cos(), (a * 0.7).sin() * 0.5, a.sin()).normalize()
    };
    let mut p = REST;
    for j in 0..k {
        p += dir_of(j) * dist * if j % 2 == 0 { 1.0 } else { -1.0 };
    }
    let local = t - k as f64 * period;
    if local >= move_s {
        return (p, 0.0);
    }
    let s = local / move_s;
    let shape = 10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5);
    let dshape = (30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / move_s;
    let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
    (p + dir_of(k) * dist * sign * shape, dist * dshape / 1000.0)
}

struct Scenes {
    rest: Stream,
    ramps: Vec<Stream>,
    reach: Stream,
}

fn scenes() -> Scenes {
    let rest = make_stream(10.0, 1, |_| (REST, 0.0));
    let ramps = SPEEDS
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            make_stream(2.0, 10 + i as u64, move |t| {
                (REST + direction() * (v * 1000.0 * t), v)
            })
        })
        .collect();
    let reach = make_stream(8.0, 99, reach_path);
    Scenes { rest, ramps, reach }
}

#[derive(Clone)]
struct Row {
    name: String,
    /// `raw`, `grid`, `chosen`, `axis` or `ema`, and the parameters (none for `raw`).
    kind: &'static str,
    params: Option<FilterParams>,
    jitter: f64,
    lags: Vec<f64>,
    reach: (f64, f64),
}

fn evaluate(name: String, kind: &'static str, p: FilterParams, sc: &Scenes) -> Row {
    Row {
        name,
        kind,
        params: Some(p),
        jitter: rest_jitter(p, &sc.rest),
        lags: SPEEDS
            .iter()
            .zip(&sc.ramps)
            .map(|(v, r)| lag_ms(p, r, *v))
            .collect(),
        reach: reach_errors(p, &sc.reach),
    }
}

/// A first-order low-pass with a constant cutoff: the 1€ filter with beta = 0.
fn ema(cutoff: f32) -> FilterParams {
    FilterParams {
        min_cutoff: cutoff,
        beta: 0.0,
        d_cutoff: 1.0,
        mode: FilterMode::Vector,
    }
}

/// The EMA cutoff whose rest jitter equals `target` (bisection; jitter grows with cutoff).
fn ema_matching(target: f64, rest: &Stream) -> f32 {
    let (mut lo, mut hi) = (0.01f32, 60.0f32);
    for _ in 0..40 {
        let mid = (lo * hi).sqrt();
        if rest_jitter(ema(mid), rest) > target {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (lo * hi).sqrt()
}

fn print_rows(rows: &[Row]) {
    println!("| filter | rest jitter RMS (mm) | lag 0.25 m/s (ms) | lag 0.5 m/s (ms) | lag 1 m/s (ms) | reach error RMS / max (mm) |");
    println!("|---|---|---|---|---|---|");
    for r in rows {
        println!(
            "| {} | {:.3} | {:.1} | {:.1} | {:.1} | {:.2} / {:.2} |",
            r.name, r.jitter, r.lags[0], r.lags[1], r.lags[2], r.reach.0, r.reach.1
        );
    }
}

/// Every row as CSV, one line each, for the tuning plot.
fn write_csv(path: &str, rows: &[Row]) -> std::io::Result<()> {
    let mut out = String::from(
        "kind,mode,min_cutoff,beta,d_cutoff,rest_jitter_mm,lag_0.25_ms,lag_0.5_ms,lag_1_ms,reach_rms_mm,reach_max_mm\n",
    );
    for r in rows {
        let (mode, mc, beta, dc) = match r.params {
            Some(p) => (
                match p.mode {
                    FilterMode::Vector => "vector",
                    FilterMode::Axis => "axis",
                },
                p.min_cutoff.to_string(),
                p.beta.to_string(),
                p.d_cutoff.to_string(),
            ),
            None => ("", String::new(), String::new(), String::new()),
        };
        out += &format!(
            "{},{mode},{mc},{beta},{dc},{:.4},{:.2},{:.2},{:.2},{:.3},{:.3}\n",
            r.kind, r.jitter, r.lags[0], r.lags[1], r.lags[2], r.reach.0, r.reach.1
        );
    }
    std::fs::write(path, out)
}

fn main() {
    // `cargo test --benches` runs bench targets with `--bench` absent; keep that quick.
    let args: Vec<String> = std::env::args().collect();
    let quick = !args.iter().any(|a| a == "--bench");
    let csv = args
        .iter()
        .position(|a| a == "--csv")
        .and_then(|i| args.get(i + 1).cloned());
    let sc = scenes();
    let raw = Row {
        name: "none (raw)".into(),
        kind: "raw",
        params: None,
        jitter: {
            let sum: f64 = sc
                .rest
                .measured
                .iter()
                .map(|m| (m.as_dvec3() - REST).length_squared())
                .sum();
            (sum / sc.rest.measured.len() as f64).sqrt()
        },
        lags: vec![0.0; 3],
        reach: (0.0, 0.0),
    };
    println!(
        "Streams: {RATE} Hz ± {:.1} ms, noise sigma {SIGMA_REST} mm per axis at rest + {SIGMA_PER_MPS} mm per m/s.\n",
        T_JITTER * 1000.0
    );
    let d = FilterParams::default();
    let min_cutoffs: &[f32] = if quick { &[1.0] } else { &[0.5, 1.0, 2.0, 3.0] };
    let betas: &[f32] = if quick {
        &[0.02]
    } else {
        &[0.005, 0.01, 0.02, 0.04, 0.08, 0.16]
    };
    let d_cutoffs: &[f32] = if quick { &[1.0] } else { &[1.0, 2.0, 4.0, 8.0] };
    let mut grid = Vec::new();
    for &dc in d_cutoffs {
        for &mc in min_cutoffs {
            for &beta in betas {
                let p = FilterParams {
                    min_cutoff: mc,
                    beta,
                    d_cutoff: dc,
                    mode: FilterMode::Vector,
                };
                let name = format!("1€ vector min_cutoff {mc} beta {beta} d_cutoff {dc}");
                grid.push((p, evaluate(name, "grid", p, &sc)));
            }
        }
    }
    println!("Grid (vector mode):\n");
    print_rows(&grid.iter().map(|(_, r)| r.clone()).collect::<Vec<_>>());
    let best = grid
        .iter()
        .filter(|(_, r)| r.jitter <= JITTER_TARGET)
        .min_by(|a, b| a.1.reach.0.total_cmp(&b.1.reach.0));
    match best {
        Some((p, _)) => println!(
            "\nLeast reach error with rest jitter <= {JITTER_TARGET} mm: min_cutoff {} beta {} d_cutoff {}",
            p.min_cutoff, p.beta, p.d_cutoff
        ),
        None => println!("\nNo setting keeps the rest jitter <= {JITTER_TARGET} mm"),
    }
    let chosen = evaluate(
        format!(
            "**1€ default** (vector, min_cutoff {}, beta {}, d_cutoff {})",
            d.min_cutoff, d.beta, d.d_cutoff
        ),
        "chosen",
        d,
        &sc,
    );
    let axis = evaluate(
        "1€ axis mode, same parameters".into(),
        "axis",
        FilterParams {
            mode: FilterMode::Axis,
            ..d
        },
        &sc,
    );
    let fc = ema_matching(chosen.jitter, &sc.rest);
    let ema_row = evaluate(
        format!("EMA, cutoff {fc:.2} Hz (same rest jitter)"),
        "ema",
        ema(fc),
        &sc,
    );
    println!("\nDefaults against an EMA with the same rest jitter:\n");
    let summary = [raw, chosen, axis, ema_row];
    print_rows(&summary);
    if let Some(path) = csv {
        let rows: Vec<Row> = summary
            .iter()
            .cloned()
            .chain(grid.into_iter().map(|(_, r)| r))
            .collect();
        if let Err(e) = write_csv(&path, &rows) {
            eprintln!("{path}: cannot write the CSV: {e}");
            std::process::exit(1);
        }
        println!("\nWrote {path} ({} rows)", rows.len());
    }
}
