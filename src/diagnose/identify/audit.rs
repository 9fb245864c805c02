//! The momentum audit with the named effects, for the adequacy checks:
//! each run with its own value of an effect that differs between runs, and
//! the ratio's σ widened by each effect's honest σ.

use crate::diagnose::evidence::Found;
use crate::diagnose::parameter_names;
use crate::effects::Effect;
use crate::model::Model;
use crate::recording::Recording;
use std::collections::BTreeMap;

/// The momentum audit with the effects `found`: its ratio is only as sure
/// as their parameters, so each is stepped by its honest σ and the
/// ratio's change adds in quadrature to the ratio's own uncertainty.
pub(super) fn audit_with(
    runs: &[(Recording, Model)],
    params: &crate::params::Params,
    experiment: &crate::recording::Experiment,
    found: &[Found],
) -> crate::momentum::FolderAudit {
    let named: Vec<Effect> = found.iter().map(|f| f.effect).collect();
    // An effect whose value differs between runs enters each run's audit
    // with that run's value: the runs' mean in every run would fail the
    // audit of the runs far from it (issue 21).
    let varies = found.iter().any(|f| {
        f.between_runs
            .as_ref()
            .is_some_and(|v| v.varies && v.per_run.len() == runs.len())
    });
    let mut a = if varies {
        let effects_of = |r: usize| -> Vec<Effect> {
            found
                .iter()
                .map(|f| {
                    match f
                        .between_runs
                        .as_ref()
                        .filter(|v| v.varies && v.per_run.len() == runs.len())
                    {
                        Some(v) => {
                            let mut e = f.effect;
                            for (j, name) in parameter_names(&f.effect).iter().enumerate() {
                                if let Some(x) = v.per_run[r].get(j).and_then(|x| e.with_parameter(name, *x)) {
                                    e = x;
                                }
                            }
                            e
                        }
                        None => f.effect,
                    }
                })
                .collect()
        };
        crate::momentum::audit_with_effects_per_run(runs, params, experiment, &effects_of)
    } else {
        crate::momentum::audit_with_effects(runs, params, experiment, &named)
    };
    let mut spread = 0.0;
    for (k, f) in found.iter().enumerate() {
        if let Some(e) = step_effect(&f.effect, &f.uncertainty) {
            let mut effs = named.clone();
            effs[k] = e;
            let b = crate::momentum::audit_with_effects(runs, params, experiment, &effs);
            if b.ratio.is_finite() {
                spread += (b.ratio - a.ratio).powi(2);
            }
        }
    }
    a.ratio_sigma = (a.ratio_sigma.powi(2) + spread).sqrt();
    a
}

/// An effect that moves the momentum audit, with its parameters stepped by
/// their uncertainties; `None` for the effects the audit does not see.
fn step_effect(e: &Effect, unc: &BTreeMap<String, f64>) -> Option<Effect> {
    let u = |k: &str| unc.get(k).copied().unwrap_or(0.0);
    match *e {
        Effect::PuckDrag { c } => Some(Effect::PuckDrag { c: c + u("c") }),
        Effect::TableTilt { gx, gy } => Some(Effect::TableTilt {
            gx: gx + u("gx"),
            gy: gy + u("gy"),
        }),
        Effect::ThrustScale { k } => Some(Effect::ThrustScale { k: k + u("k") }),
        Effect::InertiaError { link, inertia } => Some(Effect::InertiaError {
            link,
            inertia: inertia + u("inertia"),
        }),
        Effect::MassError { link, mass } => Some(Effect::MassError {
            link,
            mass: mass + u("mass"),
        }),
        Effect::JointOffset { joint, angle } => Some(Effect::JointOffset {
            joint,
            angle: angle + u("angle"),
        }),
        _ => None,
    }
}
