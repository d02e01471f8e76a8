use cell_physics::gm6020::Drive;
use cell_physics::spirob_station::*;
use spirob_design::Side;

struct Pi { kp: f64, ki: f64, i: f64, limit: f64 }
impl Pi {
    fn step(&mut self, e: f64, dt: f64) -> f64 {
        let u = self.kp * e + self.i + self.ki * e * dt;
        if u.abs() < self.limit { self.i += self.ki * e * dt; }
        u.clamp(-self.limit, self.limit)
    }
}

fn run(diam: f64, speed: f64, tl: f64, threshold: Option<f64>, grasp_a: f64, dur: usize, verbose: bool, reach: Option<&FreeReach>) -> f64 {
    let mut p = StationParams::default();
    if let Ok(v) = std::env::var("SUB") { p.body.max_substep_s = v.parse().unwrap(); }
    let objects = if diam > 0.0 { vec![fixed_object(diam, 0.1, object_on_reach_m(reach.unwrap(), diam))] } else { vec![] };
    if verbose && diam > 0.0 { println!("object at {:?}", objects[0].centre_m); }
    let mut st = SpirobStation::new(p, objects).unwrap();
    st.set_packed_left(tl, 0.5).unwrap();
    let i_hold = tl * 0.012 / 0.741;
    let w_ref = speed / 0.012;
    let mut right = Pi { kp: 0.5, ki: 10.0, i: 0.0, limit: 3.0 };
    let mut stage = 0; let mut ramp = 1.0; let mut filt = 0.0; let mut max_free: f64 = 0.0;
    let t0 = std::time::Instant::now();
    let mut frames = Vec::new();
    for ms in 0..dur {
        let fr = st.motor(Side::Right);
        filt += (fr.current_measured_a - filt) * 0.1;
        let _ = filt;
        if ms > 300 && stage == 0 { max_free = max_free.max(filt); }
        if let Some(th) = threshold {
            if stage == 0 && ms > 300 && fr.current_measured_a > th { stage = 1; if verbose { println!("contact detected at {ms} ms (truth: {:?})", st.objects().first().map(|o| o.in_contact())); } }
        }
        if stage == 1 { ramp = (ramp - 1e-3 / 0.5f64).max(0.0); if ramp == 0.0 { stage = 2; if verbose { println!("wrapped at {ms}"); } } }
        if stage == 2 && filt > grasp_a { stage = 3; if verbose { println!("grasped at {ms}"); } }
        let w = match stage { 0 | 2 => w_ref, _ => 0.0 };
        let ir = right.step(w - fr.speed_rad_s, 1e-3);
        st.step(1e-3, [Drive::Current(i_hold * ramp), Drive::Current(ir)]).unwrap();
        if verbose && ms % 300 == 0 { frames.push(st.body().unit_outlines_m()); }
        if verbose && ms % 100 == 0 {
            let fl = st.motor(Side::Left);
            let tip = st.tip_position_m();
            let q = st.body().joint_angles_rad();
            let o = st.objects().first().map(|o| (o.touching_units.clone(), o.contact_normal_n)).unwrap_or((vec![], 0.0));
            println!("t {:.1} st {stage} IR {:.3} f {:.3} IL {:.3} TL {:.2} TR {:.2} tip [{:.0},{:.0}] q0 {:.0} q10 {:.0} q20 {:.0} c {:?}", ms as f64 * 1e-3, fr.current_measured_a, filt, fl.current_measured_a, st.cable(Side::Left).tension_n, st.cable(Side::Right).tension_n, tip[0]*1e3, tip[1]*1e3, q[0].to_degrees(), q[10].to_degrees(), q[20].to_degrees(), o);
        }
    }
    if verbose { println!("elapsed {:?} max free {max_free:.3}", t0.elapsed());
        let objs: Vec<_> = st.objects().iter().map(|o| (o.centre_m, 0.5 * o.spec.diameter_m)).collect();
        svg_frames(&frames, &objs, "/tmp/frames.svg"); }
    max_free
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let diam: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(0.03);
    let speed: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.03);
    let tl: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(2.0);
    let grasp: f64 = args.get(4).map(|s| s.parse().unwrap()).unwrap_or(0.6);
    let dur: usize = std::env::var("DUR").ok().map(|v| v.parse().unwrap()).unwrap_or(5000);
    let reach = record_free_reach(StationParams::default(), tl, speed, 4.0).unwrap();
    let free = reach.right_current_a[300..].iter().fold(0.0f64, |a, &b| a.max(b));
    println!("free max {free:.3}");
    run(diam, speed, tl, Some(free + 0.01), grasp, dur, true, Some(&reach));
}

#[allow(dead_code)]
pub fn svg_frames(frames: &[Vec<[[f64; 2]; 6]>], objects: &[([f64; 2], f64)], path: &str) {
    let mut s = String::from("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"900\" height=\"700\" viewBox=\"-150 -250 450 350\"><rect x=\"-150\" y=\"-250\" width=\"450\" height=\"350\" fill=\"white\"/>\n");
    for (k, f) in frames.iter().enumerate() {
        let hue = 360.0 * k as f64 / frames.len() as f64;
        for o in f {
            s.push_str("<polygon points=\"");
            for p in o { s.push_str(&format!("{:.2},{:.2} ", p[0] * 1e3, -p[1] * 1e3)); }
            s.push_str(&format!("\" fill=\"none\" stroke=\"hsl({hue:.0},80%,40%)\" stroke-width=\"0.4\"/>\n"));
        }
    }
    for (c, r) in objects { s.push_str(&format!("<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{:.2}\" fill=\"#888\"/>\n", c[0]*1e3, -c[1]*1e3, r*1e3)); }
    s.push_str("<line x1=\"-150\" y1=\"0\" x2=\"300\" y2=\"0\" stroke=\"#ccc\" stroke-width=\"0.3\"/></svg>\n");
    std::fs::write(path, s).unwrap();
}
