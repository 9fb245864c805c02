use spacearm::math::Vec2;
use spacearm::model::{Assembly, Model, Workspace};
use spacearm::params::Params;
use spacearm::recording::{ColumnMap, read_run};
use spacearm::signal::{Differencing, Stencil};
fn main() {
    let params = Params::load("params/abv.toml".as_ref()).unwrap();
    let model = Model::new(&params, &Assembly::default()).unwrap();
    for path in std::env::args().skip(1) {
        let rec = read_run(path.as_ref(), &ColumnMap::data_txt()).unwrap();
        let st = Stencil::new(&rec.t, Differencing::Exact);
        let qd: Vec<Vec<f64>> = rec.q.iter().map(|q| st.apply(q)).collect();
        let qdd: Vec<Vec<f64>> = qd.iter().map(|q| st.apply(q)).collect();
        let thdd = st.apply(&rec.gyro_rate);
        let mut ws = Workspace::new();
        let (mut s_obs, mut s_res) = ([0.0f64; 5], [0.0f64; 5]);
        let mut cnt = 0;
        let tt = rec.realigned_time();
        for i in 4..rec.len() - 4 {
            if (tt[i]).abs() < 0.05 {
                continue;
            }
            let q = [rec.q[0][i], rec.q[1][i]];
            ws.update(&model, &q, &[rec.gyro_rate[i], qd[0][i], qd[1][i]]);
            let tau = [6.0 * rec.current[0][i], 6.0 * rec.current[1][i]];
            let a = ws.forward(&model, &tau, &model.zero_force());
            let rho = ws.acceleration(&model, &model.imu(), &[thdd[i], qdd[0][i], qdd[1][i]]);
            let cm_obs = Vec2::new(rec.accel_x[i], rec.accel_y[i]) - rho;
            let obs = [cm_obs.x, cm_obs.y, thdd[i], qdd[0][i], qdd[1][i]];
            let calc = [a.cm.x, a.cm.y, a.rot[0], a.rot[1], a.rot[2]];
            for k in 0..5 {
                s_obs[k] += obs[k] * obs[k];
                s_res[k] += (obs[k] - calc[k]).powi(2);
            }
            cnt += 1;
        }
        let names = ["xcm", "ycm", "thdd", "q1dd", "q2dd"];
        print!("{path}: ");
        for k in 0..5 {
            print!(
                "{} rms_obs {:.3} rms_res {:.4} | ",
                names[k],
                (s_obs[k] / cnt as f64).sqrt(),
                (s_res[k] / cnt as f64).sqrt()
            );
        }
        println!();
    }
}
