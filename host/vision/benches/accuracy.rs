//! Accuracy figure: mean two-way closest-point distance between the registered model and the ground-truth
//! belt surface over the synthetic scene set (flat, bent, each with and without 30 % arm occlusion, three
//! seeds each), for the three model sizes of Table I. Target: at most 1 cm (the paper cites 2.2 cm for a
//! rope). Run: `cargo bench -p belt-vision --bench accuracy`.

use belt_vision::accuracy::{scene_set, score_scenes};
use belt_vision::detect::DetectParams;

fn main() {
    let scenes = scene_set(3);
    println!(
        "{} scenes: flat, bent, flat-occluded, bent-occluded (30 % hidden by the arm) x seeds 0..3",
        scenes.len()
    );
    for (rows, cols) in [(10, 3), (15, 4), (20, 6)] {
        let params = DetectParams {
            rows,
            cols,
            ..DetectParams::default()
        };
        let scores = match score_scenes(&params, &scenes) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        };
        println!("\nmodel {rows} x {cols} ({} points)", rows * cols);
        println!(
            "  {:<14} {:>4} {:>6} {:>5} {:>4} {:>9} {:>9} {:>9} {:>9}",
            "scene", "seed", "occl%", "N", "it", "m->t mm", "t->m mm", "2-way mm", "t->nodes"
        );
        for s in &scores {
            let d = s.distance;
            println!(
                "  {:<14} {:>4} {:>6.1} {:>5} {:>4} {:>9.2} {:>9.2} {:>9.2} {:>9.2}",
                s.scene,
                s.seed,
                100.0 * s.arm_occlusion,
                s.belt_points,
                s.iterations,
                1e3 * d.model_to_truth_m,
                1e3 * d.truth_to_model_m,
                1e3 * d.two_way_m,
                1e3 * d.truth_to_nodes_m
            );
        }
        let mean = |f: &dyn Fn(&belt_vision::accuracy::SceneScore) -> f64| {
            scores.iter().map(f).sum::<f64>() / scores.len() as f64
        };
        let occluded: Vec<_> = scores.iter().filter(|s| s.arm_occlusion > 0.0).collect();
        let worst = scores
            .iter()
            .map(|s| s.distance.two_way_m)
            .fold(0.0, f64::max);
        println!(
            "  mean two-way {:.2} mm (occluded scenes {:.2} mm, worst scene {:.2} mm); target <= 10 mm, paper's rope figure 22 mm: ratio {:.1}x better than target",
            1e3 * mean(&|s| s.distance.two_way_m),
            1e3 * occluded.iter().map(|s| s.distance.two_way_m).sum::<f64>() / occluded.len().max(1) as f64,
            1e3 * worst,
            0.01 / mean(&|s| s.distance.two_way_m),
        );
    }
}
