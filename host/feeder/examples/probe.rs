use parts_feeder::arm::CellLayout;
use parts_feeder::grasp::{GraspParams, Gripper};
use parts_feeder::regrasp::*;
fn main() {
    for part in parts_feeder::catalog().unwrap() {
        let t = std::time::Instant::now();
        let model = PartModel::new(part.clone(), Gripper::default(), &GraspParams::default()).unwrap();
        let t1 = t.elapsed();
        let g = RegraspGraph::build(model, CellLayout::four_arm(), GraphParams::default()).unwrap();
        let t2 = t.elapsed();
        let acc: Vec<_> = g.model.placements.iter().enumerate().filter(|p| p.1.accepted()).map(|p| p.0).collect();
        let sp = g.layout.stations[1].position_world_m;
        let mut ok = 0; let mut okn = 0; let mut hs = vec![]; let mut cover = 0.0;
        let tq = std::time::Instant::now();
        for &p in &acc {
            let pose = nalgebra::Translation3::from(sp.coords) * g.model.placements[p].pose_surface_part(0.0, 0.0, 0.3);
            match g.plan(&pose, &SearchOptions::default()) { Ok(pl) => { ok += 1; cover += g.model.placements[p].drop_probability; hs.push((pl.handovers(), pl.surface_regrasps())); } Err(e) => println!("   {} p{}: {e}", part.name, p) }
            if g.plan(&pose, &SearchOptions { robust: false, ..Default::default() }).is_ok() { okn += 1; }
        }
        let tq = tq.elapsed() / (2 * acc.len().max(1)) as u32;
        println!("{:15} grasps {:4} placements {:2}/{:2} states {:4} nodes {:6} ho-edges {:7} model {:?} build {:?} query {:?} robust {}/{} plain {} cover {:.2} {:?}",
            part.name, g.model.grasps.len(), acc.len(), g.model.placements.len(), g.states.len(), g.nodes.len(), g.handover_edge_count(), t1, t2, tq, ok, acc.len(), okn, cover, hs);
    }
}
