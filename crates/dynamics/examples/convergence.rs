//! Discrete → continuous convergence: an N-segment crawler (segments of length L/N) sampling
//! the smooth wave of eq. (26) at its segment midpoints, against the continuous closed form.
//! Prints the error of the mean velocity and the observed order for each doubling of N.
//!
//! `cargo run --release -p peristalsis-dynamics --example convergence`

use peristalsis_dynamics::closed_form::smooth_wave_mean_velocity;
use peristalsis_dynamics::{Crawler, period_displacement};
use peristalsis_friction::PModel;
use peristalsis_kinematics::Harmonics;
use std::f64::consts::{PI, TAU};

fn main() {
    let (eps0, c, l) = (0.6, 1.5, 1.0);
    println!("# smooth wave eps0 = {eps0}, c = {c}, L = {l}; error of the mean velocity");
    println!("p,N,discrete,continuous,error,observed_order");
    for p in [0.0, 0.5, 3.0, 100.0] {
        let friction = PModel::new(p).unwrap();
        let exact = smooth_wave_mean_velocity(eps0, c, friction).unwrap();
        let mut prev: Option<f64> = None;
        for n in [8usize, 16, 32, 64, 128, 256] {
            let period = l / c;
            let phase = (0..n)
                .map(|k| PI / 2.0 - TAU * (k as f64 + 0.5) / n as f64)
                .collect();
            let h = Harmonics::new(vec![eps0; n], phase, period).unwrap();
            let crawler = Crawler::new(n, l / n as f64, friction, 1.0).unwrap();
            let v = period_displacement(&crawler, &h, 0.0, 1e-14).unwrap() / period;
            let err = (v - exact).abs();
            let order = prev
                .map(|e| format!("{:.3}", (e / err).log2()))
                .unwrap_or_default();
            println!("{p},{n},{v:.15},{exact:.15},{err:.3e},{order}");
            prev = Some(err);
        }
    }
}
