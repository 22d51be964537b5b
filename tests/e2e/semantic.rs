//! The semantic layer on whole missions (paper, sections 3, 4 and 5.4): objects found with
//! calibrated uncertainty, the improvement phase, and rooms.

use engine::Strategy;

use crate::support::run_builtin;

/// pacom with `combined` over several seeds: the final map finds the objects and little else,
/// the improvement phase lowers the error and deletes false detections, the 95 % ellipses are
/// calibrated, and the rooms are the world's.
#[test]
fn pacom_semantic_map_over_seeds() {
    let seeds = 1..=5;
    let (mut errors_before, mut errors_after) = (Vec::new(), Vec::new());
    let (mut inside, mut found) = (0.0, 0.0);
    let mut removed_false = 0;
    for seed in seeds {
        let r = run_builtin("pacom", Strategy::Combined, seed);
        println!("{}", r.summary_line());
        let (before, after) = (&r.objects.before_improvement, &r.objects.after);
        println!(
            "  before: {} tracks, {} true, {} false, mean error {:?}; after: {} tracks, {} true, {} false, mean error {:?}; improvement {:?}",
            before.tracks,
            before.true_positives,
            before.false_positives,
            before.mean_error_m,
            after.tracks,
            after.true_positives,
            after.false_positives,
            after.mean_error_m,
            r.improvement
        );
        assert_eq!(r.outcome.name(), "complete", "seed {seed}");
        assert_eq!(r.collisions, 0, "seed {seed}");
        assert!(after.recall >= 0.9, "seed {seed}: recall {}", after.recall);
        assert!(
            after.precision >= 0.9,
            "seed {seed}: precision {}",
            after.precision
        );
        assert!(
            r.improvement.visits > 0,
            "seed {seed}: no improvement visit"
        );
        removed_false += before.false_positives.saturating_sub(after.false_positives);
        errors_before.push(before.mean_error_m.expect("objects found"));
        errors_after.push(after.mean_error_m.expect("objects found"));
        let c = after.consistency.expect("objects found");
        inside += c * after.true_positives as f64;
        found += after.true_positives as f64;
        assert_eq!(r.rooms.truth_count, Some(4));
        assert_eq!(r.rooms.detected, 4, "seed {seed}: {:?}", r.rooms);
        assert!(
            r.rooms.match_fraction.expect("rooms") >= 0.9,
            "seed {seed}: {:?}",
            r.rooms
        );
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (before, after) = (mean(&errors_before), mean(&errors_after));
    assert!(after < before, "mean error {before} -> {after}");
    assert!(removed_false >= 1, "no false detection removed");
    // Calibrated, not overconfident: about 95 % of true objects inside their 95 % ellipse
    // (50 objects: the binomial spread is about 3 %).
    let consistency = inside / found;
    println!(
        "consistency {consistency:.3} over {found} objects; mean error {before:.3} -> {after:.3} m"
    );
    assert!(
        (0.85..=1.0).contains(&consistency),
        "consistency {consistency}"
    );
}
