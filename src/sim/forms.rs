//! Model forms: the choices of the simulator that a real rig, or another
//! simulator, may make differently (the independent simulator of
//! `../shared/samples2` makes several of them differently). Each is optional;
//! an absent form is today's behaviour, so the bundled data do not change.
//!
//! They come from the `[forms]` table of the scenario file and from
//! repeatable `spacearm simulate --form KEY=VALUE` flags (which override
//! the file), and `truth.json` records the forms that were set, with the
//! defaults they depend on filled in, under `"forms"`.
//!
//! ```toml
//! [forms]
//! current_noise_before = 0.012   # A rms, before the clip (default: [sensors] current_noise)
//! current_noise_after = 0.004    # A rms, after the clip, before the ADC (default 0)
//! initial_attitude = "half_swing" # "uniform" (default) | "around" | "half_swing"
//! attitude_spread = 0.5          # rad, half-width of the uniform draw
//! coulomb_smoothing = 0.005      # rad/s, ε of −f·tanh(q̇/ε) (default 0.01)
//! pucks = "link_cms"             # "params" (default) | "link_cms" | "none"
//! extra_pucks = [{ link = 0, at = [0.0, 0.0] }]
//! encoder_counts = 16384         # counts/rev (default: [sensors] encoder_counts)
//! controller = "back_emf"        # "motor_curve" (default) | "back_emf"
//! supply_voltage = 18.0          # V, back_emf only
//! armature_resistance = 2.5      # Ω, back_emf only
//! ```

use super::plant::COULOMB_SMOOTHING;
use super::settings::Sensors;
use crate::model::{Model, Workspace};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How the initial attitude θ0 of each run is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeRule {
    /// θ0 ~ U(−π, π) (today's).
    Uniform,
    /// θ0 = `attitude_centre` + U(−`attitude_spread`, `attitude_spread`).
    Around,
    /// θ0 = −Δθ/2 + U(−`attitude_spread`, `attitude_spread`), Δθ the base
    /// rotation that the commanded joint motion causes at zero angular
    /// momentum along the straight joint-space path from start to end (the
    /// independent simulator's rule, with spread 0.5 rad).
    HalfSwing,
}

/// Where the air-bearing pucks are (they matter through `puck_drag`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PuckLayout {
    /// The parameter file's pucks (today's: three under the base, one under
    /// joint 2, one under the end point).
    Params,
    /// One puck under the CM of every link of the parameter file (base
    /// included; a brace gets none).
    LinkCms,
    /// No puck but `extra_pucks`.
    None,
}

/// A puck added to the layout.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PuckAt {
    /// Link of the parameter file, 0 = base.
    pub link: usize,
    /// Position in that link's frame (m).
    pub at: [f64; 2],
}

/// The drives' motor model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerForm {
    /// Today's: PD in current mode, the controller's current limit, then
    /// the DC motor's curve from the parameters' stall current i_s and
    /// no-load speed ω₀: i ∈ [−i_s (1 + q̇/ω₀), i_s (1 − q̇/ω₀)].
    MotorCurve,
    /// The independent simulator's: the same PD in current mode and current
    /// limit, then an H-bridge of supply V into the armature resistance R
    /// with back-EMF constant K_b = the true k_τ: |R i + K_b q̇| ≤ V (no-load
    /// link speed V/k_τ = 3 rad/s at 18 V, against 10 rad/s today, so the
    /// joints slew on the voltage limit, and a `torque_constant` effect
    /// changes the back-EMF too).
    BackEmf,
}

/// The forms of a simulation; `None` everywhere is today's simulator.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Forms {
    /// Current-sensor noise before the `current_clip` saturation (A rms);
    /// default `[sensors] current_noise`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current_noise_before: Option<f64>,
    /// Current-sensor noise after the saturation, before the ADC (A rms);
    /// default 0, which leaves a clipped plateau exact.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current_noise_after: Option<f64>,
    /// The rule of the initial attitude; default `uniform`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_attitude: Option<AttitudeRule>,
    /// Centre of the `around` rule (rad); default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attitude_centre: Option<f64>,
    /// Half-width of the `around` and `half_swing` rules (rad); default 0.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attitude_spread: Option<f64>,
    /// ε of the Coulomb friction −f·tanh(q̇/ε) (rad/s); default 0.01
    /// (the independent simulator uses 0.005).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coulomb_smoothing: Option<f64>,
    /// The puck layout; default `params`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pucks: Option<PuckLayout>,
    /// Pucks added to the layout.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extra_pucks: Option<Vec<PuckAt>>,
    /// Encoder resolution (counts/rev); default `[sensors] encoder_counts`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoder_counts: Option<u32>,
    /// The drives' motor model; default `motor_curve`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerForm>,
    /// H-bridge supply (V) of `back_emf`; default 18.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supply_voltage: Option<f64>,
    /// Armature resistance (Ω) of `back_emf`; default 2.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub armature_resistance: Option<f64>,
}

/// The keys of `[forms]`, for messages.
pub const KEYS: &[&str] = &[
    "current_noise_before",
    "current_noise_after",
    "initial_attitude",
    "attitude_centre",
    "attitude_spread",
    "coulomb_smoothing",
    "pucks",
    "extra_pucks",
    "encoder_counts",
    "controller",
    "supply_voltage",
    "armature_resistance",
];

/// Default half-width of the `around` and `half_swing` attitude rules (rad).
pub const ATTITUDE_SPREAD: f64 = 0.5;
/// Default H-bridge supply of `back_emf` (V).
pub const SUPPLY_VOLTAGE: f64 = 18.0;
/// Default armature resistance of `back_emf` (Ω).
pub const ARMATURE_RESISTANCE: f64 = 2.5;

impl Forms {
    /// No form set: today's simulator.
    pub fn is_default(&self) -> bool {
        *self == Forms::default()
    }

    /// Check the values; messages name the key (`forms.<key> = value: expected …`).
    pub fn check(&self) -> Result<(), String> {
        let nonneg = |k: &str, v: Option<f64>| match v {
            Some(x) if !(x.is_finite() && x >= 0.0) => Err(format!("forms.{k} = {x}: expected a finite number ≥ 0")),
            _ => Ok(()),
        };
        let positive = |k: &str, v: Option<f64>| match v {
            Some(x) if !(x.is_finite() && x > 0.0) => {
                Err(format!("forms.{k} = {x}: expected a positive, finite number"))
            }
            _ => Ok(()),
        };
        nonneg("current_noise_before", self.current_noise_before)?;
        nonneg("current_noise_after", self.current_noise_after)?;
        let rule = self.initial_attitude.unwrap_or(AttitudeRule::Uniform);
        if let Some(c) = self.attitude_centre {
            if rule != AttitudeRule::Around {
                return Err(format!(
                    "forms.attitude_centre = {c} needs forms.initial_attitude = \"around\" (it is \"{}\")",
                    rule.name()
                ));
            }
            if !c.is_finite() {
                return Err(format!("forms.attitude_centre = {c}: expected a finite angle (rad)"));
            }
        }
        if let Some(s) = self.attitude_spread {
            if rule == AttitudeRule::Uniform {
                return Err(format!(
                    "forms.attitude_spread = {s} needs forms.initial_attitude = \"around\" or \"half_swing\""
                ));
            }
            if !(s.is_finite() && (0.0..=PI).contains(&s)) {
                return Err(format!(
                    "forms.attitude_spread = {s}: expected a half-width in [0, π] rad"
                ));
            }
        }
        positive("coulomb_smoothing", self.coulomb_smoothing)?;
        if let Some(pucks) = &self.extra_pucks {
            for (i, p) in pucks.iter().enumerate() {
                if !(p.at[0].is_finite() && p.at[1].is_finite()) {
                    return Err(format!(
                        "forms.extra_pucks[{i}].at = {:?}: expected finite (x, y) in m",
                        p.at
                    ));
                }
            }
        }
        if let Some(c) = self.encoder_counts
            && c < 2
        {
            return Err(format!("forms.encoder_counts = {c}: expected at least 2 counts/rev"));
        }
        let emf = self.controller == Some(ControllerForm::BackEmf);
        for (k, v) in [
            ("supply_voltage", self.supply_voltage),
            ("armature_resistance", self.armature_resistance),
        ] {
            if let Some(x) = v
                && !emf
            {
                return Err(format!("forms.{k} = {x} needs forms.controller = \"back_emf\""));
            }
            positive(k, v)?;
        }
        Ok(())
    }

    /// The forms with the defaults they depend on filled in (what
    /// `truth.json` records): the spread of a non-uniform attitude rule, the
    /// centre of `around`, the supply and resistance of `back_emf`.
    pub fn resolved(&self) -> Forms {
        let mut f = self.clone();
        match f.initial_attitude {
            Some(AttitudeRule::Around) => {
                f.attitude_centre.get_or_insert(0.0);
                f.attitude_spread.get_or_insert(ATTITUDE_SPREAD);
            }
            Some(AttitudeRule::HalfSwing) => {
                f.attitude_spread.get_or_insert(ATTITUDE_SPREAD);
            }
            _ => {}
        }
        if f.controller == Some(ControllerForm::BackEmf) {
            f.supply_voltage.get_or_insert(SUPPLY_VOLTAGE);
            f.armature_resistance.get_or_insert(ARMATURE_RESISTANCE);
        }
        f
    }

    /// Override with `KEY=VALUE` pairs (the `--form` flags). VALUE is a TOML
    /// value (`0.004`, `"back_emf"` or bare `back_emf`, `[{ link = 0, at = [0.0, 0.0] }]`).
    pub fn with_overrides(&self, pairs: &[String]) -> Result<Forms, String> {
        let mut table = toml::Table::try_from(self).map_err(|e| e.to_string())?;
        for pair in pairs {
            let (key, value) = pair
                .split_once('=')
                .ok_or_else(|| format!("--form {pair}: expected KEY=VALUE, e.g. --form coulomb_smoothing=0.005"))?;
            let key = key.trim();
            if !KEYS.contains(&key) {
                return Err(format!(
                    "--form {pair}: unknown form `{key}`; the forms are {}",
                    KEYS.join(", ")
                ));
            }
            let value = value.trim();
            let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
                .ok()
                .and_then(|mut t| t.remove("v"))
                .unwrap_or_else(|| toml::Value::String(value.to_string()));
            table.insert(key.to_string(), parsed);
        }
        let forms: Forms = table
            .try_into()
            .map_err(|e: toml::de::Error| format!("--form: {}", e.message().trim_end()))?;
        forms.check().map_err(|m| format!("--form: {m}"))?;
        Ok(forms)
    }

    /// The sensor settings with the forms applied (the current noise before
    /// the clip, the encoder resolution).
    pub fn sensors(&self, s: &Sensors) -> Sensors {
        let mut s = s.clone();
        if let Some(c) = self.current_noise_before {
            s.current_noise = c;
        }
        if let Some(c) = self.encoder_counts {
            s.encoder_counts = c;
        }
        s
    }

    /// ε of the Coulomb friction (rad/s).
    pub fn coulomb_width(&self) -> f64 {
        self.coulomb_smoothing.unwrap_or(COULOMB_SMOOTHING)
    }

    /// The controller description written into `truth.json`.
    pub fn controller_text(&self) -> String {
        match self.controller {
            Some(ControllerForm::BackEmf) => {
                let f = self.resolved();
                format!(
                    "PD position control in the motor controller, on the drive's own angle (zeroed like the encoder): current = clip((kp*(q_cmd - q_drive) - kd*qd)/k_tau_nominal, +-current_limit), then the H-bridge limit |R*current + K_b*qd| <= V with V = {} V, R = {} ohm, K_b = k_tau_true; torque = k_tau_true * current; command steps from q_start to q_end at line 101",
                    f.supply_voltage.unwrap_or(SUPPLY_VOLTAGE),
                    f.armature_resistance.unwrap_or(ARMATURE_RESISTANCE)
                )
            }
            _ => CONTROLLER.to_string(),
        }
    }
}

impl AttitudeRule {
    /// The name in the scenario file.
    pub fn name(&self) -> &'static str {
        match self {
            AttitudeRule::Uniform => "uniform",
            AttitudeRule::Around => "around",
            AttitudeRule::HalfSwing => "half_swing",
        }
    }
}

/// Steps of the path integral of [`attitude_swing`].
const SWING_STEPS: usize = 256;

/// The base rotation Δθ caused by moving the free joints from `q_from` to
/// `q_to` along a straight joint-space line at zero angular momentum about
/// the system CM: H_θθ dθ + Σ_k H_θk dq_k = 0 (thesis §3.1.4, the first
/// rotational row of H⁺), integrated by the midpoint rule.
pub fn attitude_swing(model: &Model, q_from: &[f64], q_to: &[f64]) -> f64 {
    let n = model.n_joints();
    let mut ws = Workspace::new();
    let mut q = [0.0; crate::model::MAX_JOINTS];
    let rates = [0.0; crate::model::MAX_BODIES];
    let mut swing = 0.0;
    for s in 0..SWING_STEPS {
        let f = (s as f64 + 0.5) / SWING_STEPS as f64;
        for k in 0..n {
            q[k] = q_from[k] + f * (q_to[k] - q_from[k]);
        }
        ws.update(model, &q[..n], &rates[..n + 1]);
        let mut dq_term = 0.0;
        for k in 0..n {
            dq_term += ws.h_rot(0, k + 1) * (q_to[k] - q_from[k]) / SWING_STEPS as f64;
        }
        swing -= dq_term / ws.h_rot(0, 0);
    }
    swing
}

/// The controller description written into truth files (today's drive;
/// [`Forms::controller_text`] describes the others).
pub const CONTROLLER: &str = "PD position control in the motor controller: current = clip((kp*(q_cmd - q) - kd*qd)/k_tau_nominal, +-current_limit), then the DC motor voltage limit current in [-i_stall*(1 + qd/w0), i_stall*(1 - qd/w0)]; torque = k_tau_true * current; command steps from q_start to q_end at line 101";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_parse_and_check() {
        let f = Forms::default()
            .with_overrides(&[
                "controller=back_emf".into(),
                "current_noise_after=0.004".into(),
                "extra_pucks=[{ link = 0, at = [0.0, 0.01] }]".into(),
            ])
            .unwrap();
        assert_eq!(f.controller, Some(ControllerForm::BackEmf));
        assert_eq!(f.current_noise_after, Some(0.004));
        assert_eq!(f.extra_pucks.as_ref().unwrap()[0].at, [0.0, 0.01]);
        let r = f.resolved();
        assert_eq!(r.supply_voltage, Some(18.0));
        let json = serde_json::to_string(&r).unwrap();
        assert!(
            json.contains("\"controller\":\"back_emf\"") && !json.contains("pucks\":null"),
            "{json}"
        );

        let e = Forms::default().with_overrides(&["slosh=1".into()]).unwrap_err();
        assert!(
            e.contains("unknown form `slosh`") && e.contains("coulomb_smoothing"),
            "{e}"
        );
        let e = Forms::default()
            .with_overrides(&["coulomb_smoothing=-1".into()])
            .unwrap_err();
        assert!(e.contains("forms.coulomb_smoothing = -1"), "{e}");
        let e = Forms::default().with_overrides(&["controller=pid".into()]).unwrap_err();
        assert!(e.contains("pid") && e.contains("back_emf"), "{e}");
        let e = Forms::default()
            .with_overrides(&["supply_voltage=12".into()])
            .unwrap_err();
        assert!(e.contains("needs forms.controller"), "{e}");
        let e = Forms::default()
            .with_overrides(&["attitude_centre=0.3".into()])
            .unwrap_err();
        assert!(e.contains("needs forms.initial_attitude"), "{e}");
        assert!(Forms::default().is_default());
    }
}
