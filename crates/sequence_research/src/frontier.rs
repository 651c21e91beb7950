//! Tau against c2st for the drawn plans (`packing eval --frontier`): how much agreement with
//! people a way of drawing buys, and how much it costs in looking human.

use crate::c2st::c2st;
use crate::eval::{folds_by_participant, kendall_tau, mean, mean_sd, training_part, EvalConfig};
use boxed::Demonstration;
use sequence::{train, Method, Model};
use serde::Serialize;

/// One point of [`frontier`]: a way of drawing plans, its tau and c2st.
#[derive(Debug, Clone, Serialize)]
pub struct FrontierPoint {
    pub method: String,
    pub temperature: f64,
    pub draws: usize,
    /// Mean and sd over folds (seed 0).
    pub tau: [f64; 2],
    /// Mean and sd over seeds (each the mean over folds).
    pub c2st: [f64; 2],
}

/// Tau against c2st for the drawn plans: one sample at several temperatures, the medoid of
/// several numbers of draws (and at a lower temperature), each over `cfg.c2st_seeds` seeds.
pub fn frontier(demos: &[Demonstration], cfg: &EvalConfig) -> Vec<FrontierPoint> {
    let k = cfg.folds.max(2);
    let fold = folds_by_participant(demos, k);
    let models: Vec<Model> = (0..k)
        .map(|f| {
            let train_set = training_part(demos, &fold, f);
            train(&train_set, &cfg.params)
        })
        .collect();
    let real: Vec<Vec<String>> = demos.iter().map(|d| d.objects.clone()).collect();
    let mut points = Vec::new();
    let configs: Vec<(Method, f64, usize)> = [0.5, 0.7, 1.0, 1.5]
        .iter()
        .map(|&t| (Method::ChoiceSample, t, 1))
        .chain([4, 16, 64].iter().map(|&d| (Method::ChoiceMedoid, 1.0, d)))
        .chain([
            (Method::ChoiceMedoid, 0.7, 16),
            (Method::ChoiceMedoid, 0.5, 16),
        ])
        .collect();
    for (method, temperature, draws) in configs {
        let mut taus = vec![Vec::new(); k];
        let mut c2sts = Vec::new();
        for seed in 0..cfg.c2st_seeds.max(1) as u64 {
            let fake: Vec<Vec<String>> = (0..demos.len())
                .map(|i| {
                    let mut m = models[fold[i]].clone();
                    m.sampling = sequence::Sampling {
                        seed,
                        temperature,
                        draws,
                    };
                    let d = &demos[i];
                    let plan = m.plan_on(method, &[], &d.objects, &d.table).objects;
                    if seed == 0 {
                        if let Some(t) = kendall_tau(&plan, &demos[i].objects) {
                            taus[fold[i]].push(t);
                        }
                    }
                    plan
                })
                .collect();
            c2sts.push(mean(&c2st(&real, &fake, &fold, k, cfg.c2st_l2)));
        }
        let fold_tau: Vec<f64> = taus.iter().map(|t| mean(t)).collect();
        points.push(FrontierPoint {
            method: method.to_string(),
            temperature,
            draws,
            tau: mean_sd(&fold_tau),
            c2st: mean_sd(&c2sts),
        });
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frontier_has_a_point_per_way_of_drawing_and_the_sharper_draws_agree_more() {
        let demos = crate::synth::demonstrations(8, 60, 10, 2, 3);
        let cfg = EvalConfig {
            folds: 3,
            c2st_seeds: 2,
            ..EvalConfig::default()
        };
        let points = frontier(&demos, &cfg);
        assert_eq!(points.len(), 9);
        let tau = |m: &str, t: f64, d: usize| {
            points
                .iter()
                .find(|p| p.method == m && p.temperature == t && p.draws == d)
                .map(|p| p.tau[0])
                .unwrap()
        };
        assert!(tau("choice_sample", 0.5, 1) > tau("choice_sample", 1.5, 1));
        assert!(points.iter().all(|p| (0.0..=1.0).contains(&p.c2st[0])));
    }
}
