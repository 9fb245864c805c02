//! A SPOT run's flight from the power-on to its last line: the air's
//! kick, the servos engaging, the lab's PD and its thrusters' PWM, with the
//! camera's frames sampled on the way.

use super::controller::LabPd;
use super::plant::{Drive, SpotInstant, SpotPlant};
use super::scenario::ArmForm;
use super::sensors::LineLog;
use super::timeline::{Plan, Timeline};
use super::{Frames, SpotConfig, advance};
use crate::math::{Vec2, rotate};
use crate::model::{MAX_JOINTS, Workspace};
use crate::ode::{self, Stats};
use crate::thrusters::allocation::{Layout as ThrusterLayout, MAX_THRUSTERS};
use crate::thrusters::pwm::{Period, Valves};

/// What a run's flight reads: the plant, the thrusters' layout and valves,
/// the timeline and the plan.
pub(super) struct Flight<'a> {
    pub(super) cfg: &'a SpotConfig,
    pub(super) plant: &'a SpotPlant,
    pub(super) layout: &'a ThrusterLayout,
    pub(super) valves: &'a Valves,
    pub(super) tl: &'a Timeline,
    pub(super) plan: &'a Plan,
    pub(super) arm: ArmForm,
    pub(super) index: usize,
}

impl Flight<'_> {
    /// From the power-on to the last line: the air's kick, the servos
    /// engaging, the lab's PD and its PWM, one line logged per line of the
    /// timeline (into `lines`), the camera's frames on the way. Returns the
    /// drive's changes (for the PWM counts) and the integrator's counts.
    pub(super) fn fly(
        &self,
        ws: &mut Workspace,
        y: &mut [f64],
        frames: &mut Frames,
        lines: &mut Vec<LineLog>,
        mut arm_cmd: [f64; MAX_JOINTS],
        impulse: Option<(f64, f64)>,
    ) -> anyhow::Result<(Edges, Stats)> {
        let (cfg, plant, layout, valves, tl, plan, arm, index) = (
            self.cfg,
            self.plant,
            self.layout,
            self.valves,
            self.tl,
            self.plan,
            self.arm,
            self.index,
        );
        let sc = &cfg.scenario;
        let d = plan.rest.len() + 3;
        let t_on = tl.t[tl.k_on];
        y[d] = plan.kick[0];
        y[d + 1] = plan.kick[1];
        y[d + 2] = plan.kick[2];
        // The servos engage after their first powered reading, as in the lab's
        // logs: the line of the power-on reads 0, the next one the resting
        // pose (servo rate 0, the gyro still), and the motion shows from the
        // line after (ExperimentData_RED_2023_4_7_11_26/ExpLog1, lines 294-297).
        let engage_after = (tl.k_on + 1).min(tl.len() - 1);
        let mut drive = Drive {
            floating: true,
            powered: false,
            command: arm_cmd,
            thrust: [0.0; MAX_THRUSTERS],
            base_torque: impulse.map_or(0.0, |(j, dur)| j / dur),
        };
        let t_ctrl = tl.t[tl.k_ctrl];
        let mut pd = LabPd::new(&sc.controller, sc.timing.line_period);
        let mut edges = Edges {
            impulse_end: impulse.map_or(f64::INFINITY, |(_, dur)| t_on + dur),
            next_pwm: t_ctrl,
            pieces: Vec::with_capacity(MAX_THRUSTERS + 2),
            piece: 0,
            latest: None,
            periods: 0,
            saturated: 0,
        };
        let mut t_cur = t_on;
        let mut h = None;
        let mut stats = Stats::default();
        let fail = |e: ode::IntegrationError| anyhow::anyhow!("run {}: integration failed: {e}", index + 1);
        for k in tl.k_on..tl.len() {
            let t_k = tl.t[k];
            while let Some(edge) = edges.next_before(t_k) {
                advance(plant, ws, &drive, y, t_cur, edge, &mut h, &cfg.tol, frames, &mut stats).map_err(fail)?;
                t_cur = edge;
                edges.apply(edge, &mut drive, layout, valves);
            }
            advance(plant, ws, &drive, y, t_cur, t_k, &mut h, &cfg.tol, frames, &mut stats).map_err(fail)?;
            t_cur = t_k;
            let inst: SpotInstant = plant.evaluate(ws, y, &drive);
            // The lab's software on this line.
            let command = match tl.frame_of_line[k] {
                Some(j) if k >= tl.k_ctrl => {
                    let meas = frames.logs[j].red;
                    let c = pd.step(meas, plan.setpoint(t_k));
                    edges.latest = Some((c, meas[2]));
                    Some(c)
                }
                _ => None,
            };
            if drive.powered {
                plan.arm_command(&sc.servos.start_pose, t_k, &mut arm_cmd);
            }
            lines.push(LineLog {
                inst,
                command,
                arm_command: arm_cmd,
            });
            if k == engage_after {
                drive.powered = arm == ArmForm::Powered;
            }
            drive.command = arm_cmd;
        }

        Ok((edges, stats))
    }
}

/// The drive's changes between the lines: the end of the power-on
/// impulse, the PWM periods (from the control phase's start) and the
/// pieces of each period in which the valves' forces are constant.
pub(super) struct Edges {
    impulse_end: f64,
    next_pwm: f64,
    pieces: Vec<(f64, f64, [f64; MAX_THRUSTERS])>,
    piece: usize,
    /// The lab's latest command and the attitude it was computed with.
    latest: Option<([f64; 3], f64)>,
    pub(super) periods: usize,
    pub(super) saturated: usize,
}

impl Edges {
    /// The next change before `t_k`, if there is one.
    fn next_before(&self, t_k: f64) -> Option<f64> {
        let piece_end = self.pieces.get(self.piece).map_or(f64::INFINITY, |p| p.1);
        let edge = self.impulse_end.min(self.next_pwm).min(piece_end);
        (edge < t_k).then_some(edge)
    }

    /// The drive after the change at `edge`.
    fn apply(&mut self, edge: f64, drive: &mut Drive, layout: &ThrusterLayout, valves: &Valves) {
        let piece_end = self.pieces.get(self.piece).map_or(f64::INFINITY, |p| p.1);
        if edge == self.impulse_end {
            drive.base_torque = 0.0;
            self.impulse_end = f64::INFINITY;
        }
        if edge == piece_end {
            self.piece += 1;
            drive.thrust = self.pieces.get(self.piece).map_or([0.0; MAX_THRUSTERS], |p| p.2);
        }
        if edge == self.next_pwm {
            // A PWM period: the latest command, in the body frame of the
            // attitude it was computed with, allocated at nominal force.
            let (period, saturated) = pwm_period(layout, valves, self.latest);
            self.periods += 1;
            self.saturated += usize::from(saturated);
            self.pieces.clear();
            let pieces = &mut self.pieces;
            period.pieces(layout, valves, |s0, s1, f| pieces.push((edge + s0, edge + s1, *f)));
            self.piece = 0;
            drive.thrust = self.pieces[0].2;
            self.next_pwm = edge + valves.period;
        }
    }
}

/// One PWM period: the latest command (with the attitude it was computed
/// with) in the body frame, allocated at nominal force; and whether the
/// allocation saturated.
fn pwm_period(layout: &ThrusterLayout, valves: &Valves, latest: Option<([f64; 3], f64)>) -> (Period, bool) {
    let (cmd, th) = latest.unwrap_or(([0.0; 3], 0.0));
    let fb = rotate(-th, Vec2::new(cmd[0], cmd[1]));
    let a = layout.allocate([fb.x, fb.y, cmd[2]]);
    (Period::new(&a.duty, layout.len(), valves), a.saturated)
}
