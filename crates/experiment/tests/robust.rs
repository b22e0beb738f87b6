//! The library's answers to bad input: arbitrary configuration text never panics, a tampered
//! checkpoint is an error naming what is wrong, and unstable episodes never outrank stable ones.
use std::fs;

use evo::EvolutionState;
use experiment::evolve::{self, EvolveOptions, Outcome};
use experiment::{ExperimentConfig, Overrides};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use runfmt::{Checkpoint, ConfigDoc, Manifest};

#[test]
fn arbitrary_and_mutated_configuration_text_is_an_error_not_a_panic() {
    let valid = serde_json::to_string_pretty(&ExperimentConfig::for_task(registry::ANT)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut refused = 0;
    for k in 0..3000 {
        let mut b = valid.clone().into_bytes();
        match k % 4 {
            0 => {
                let i = rng.gen_range(0..b.len());
                b[i] = rng.gen_range(b' '..=b'~');
            }
            1 => b.truncate(rng.gen_range(0..b.len())),
            2 => {
                let i = rng.gen_range(0..b.len());
                b.insert(i, rng.gen_range(b' '..=b'~'));
            }
            _ => b = (0..rng.gen_range(0..64)).map(|_| rng.gen()).collect(),
        }
        let text = String::from_utf8_lossy(&b);
        let r = std::panic::catch_unwind(|| {
            ExperimentConfig::from_json(&text, None, "fuzz.json").and_then(|c| c.validate())
        })
        .unwrap_or_else(|_| panic!("mutant {k} panicked: {text}"));
        refused += usize::from(r.is_err());
    }
    assert!(refused > 2000, "only {refused} refused");
}

fn walker(seed: u64) -> ExperimentConfig {
    let mut cfg = ExperimentConfig::for_task(registry::WALKER2D);
    cfg.set_size = 4;
    cfg.n_step = 100;
    cfg.run.generations = 20;
    cfg.run.seed = seed;
    cfg
}

#[test]
fn a_tampered_checkpoint_with_a_valid_checksum_is_refused_by_what_it_breaks() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("r");
    let opts = EvolveOptions {
        stop_after: Some(3),
        ..EvolveOptions::default()
    };
    let r = evolve::start(walker(1), &run, &opts, &mut |_| {}).unwrap();
    assert_eq!(r, Outcome::Paused { generation: 3 });
    let manifest: Manifest<ConfigDoc> = Manifest::read(&run).unwrap();
    let cp: Checkpoint<EvolutionState> = Checkpoint::read(&run, &manifest.config_hash).unwrap();
    // Edit the state as a JSON document, re-encode it with a correct checksum.
    let mut state = serde_json::to_value(&cp.state).unwrap();
    state["current"]["members"][0] = 99.into();
    let tampered = Checkpoint {
        state: serde_json::from_value::<EvolutionState>(state).unwrap(),
        ..cp
    };
    tampered.write(&run, &manifest.config_hash).unwrap();
    let e = evolve::resume(&run, &Overrides::default(), &opts, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("cell 99") && e.contains("checkpoint"), "{e}");
    // Another run's checkpoint is refused too.
    let other = tmp.path().join("o");
    evolve::start(walker(2), &other, &opts, &mut |_| {}).unwrap();
    fs::copy(other.join("checkpoint.bin"), run.join("checkpoint.bin")).unwrap();
    let e = evolve::resume(&run, &Overrides::default(), &opts, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("another configuration"), "{e}");
}

#[test]
fn unstable_episodes_score_minus_infinity_and_are_counted_everywhere() {
    // An Ant whose constraint buffer holds one row: MuJoCo overflows it at once, every episode
    // is unstable (a state no ranking may prefer to a stable one).
    let mut cfg = ExperimentConfig::for_task(registry::ANT);
    cfg.set_size = 1;
    cfg.n_step = 20;
    cfg.run.generations = 2;
    cfg.options.ant.spec.size = Some(morph::mjcf::DataSize {
        njmax: 1,
        nconmax: 1,
    });
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("u");
    let Outcome::Done(s) =
        evolve::start(cfg, &run, &EvolveOptions::default(), &mut |_| {}).unwrap()
    else {
        panic!("not done")
    };
    assert!(s.unstable_episodes > 0);
    assert_eq!(s.generalist_mean, f64::NEG_INFINITY);
    // The files hold the −∞ and read back (JSON has no infinities: runfmt writes "-inf").
    let m: Manifest<ConfigDoc> = Manifest::read(&run).unwrap();
    assert_eq!(m.summary.unwrap().generalist_mean, f64::NEG_INFINITY);
    let scores = experiment::score::evaluate(
        &run,
        &[morph::SetKind::Default],
        std::time::Duration::from_secs(1),
        &experiment::Interrupt::new(),
        &|_| {},
    )
    .unwrap();
    assert_eq!(scores[0].unstable, vec![1]);
    let rows: Vec<runfmt::ScoreRow> =
        runfmt::read_set_csv(&run.join("eval/default-scores.csv"), registry::ANT).unwrap();
    assert_eq!((rows[0].nearest, rows[0].unstable), (f64::NEG_INFINITY, 1));
    let long: Vec<runfmt::EvalRow> =
        runfmt::read_set_csv(&run.join("eval/default.csv"), registry::ANT).unwrap();
    assert!(long[0].unstable && long[0].reward.is_finite());
}
