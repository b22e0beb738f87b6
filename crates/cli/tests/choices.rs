//! Every choice the command line takes by name (`clap::ValueEnum`) reads the same through the
//! library type's own `FromStr`, which the Python package and `cargo xtask` use: each name and
//! alias the help accepts stands for the same value, and a name it does not know is refused
//! with the library's message.
use std::fmt::Debug;
use std::str::FromStr;

use clap::ValueEnum;

fn agree<T>(what: &str)
where
    T: ValueEnum + FromStr + PartialEq + Debug,
    T::Err: std::fmt::Display,
{
    for v in T::value_variants() {
        let pv = v.to_possible_value().expect("no hidden variants");
        for name in pv.get_name_and_aliases() {
            match <T as FromStr>::from_str(name) {
                Ok(parsed) => assert_eq!(&parsed, v, "{what}: `{name}`"),
                Err(e) => panic!("{what}: the command line takes `{name}`, FromStr says {e}"),
            }
        }
    }
    let e = <T as FromStr>::from_str("no-such-name")
        .err()
        .map(|e| e.to_string());
    let e = e.unwrap_or_else(|| panic!("{what}: `no-such-name` read as a value"));
    assert!(e.contains("no-such-name"), "{what}: {e}");
}

#[test]
fn every_named_choice_reads_the_same_through_from_str() {
    agree::<registry::Task>("task");
    agree::<registry::GridPreset>("grid");
    agree::<evo::Algo>("algo");
    agree::<evo::ScheduleKind>("schedule");
    agree::<evo::NetworkVariant>("network");
    agree::<evo::SplitRule>("split");
    agree::<evo::ReplaceRule>("replace");
    agree::<evo::BranchGate>("branch gate");
    agree::<evo::SingleStagnation>("single stagnation");
    agree::<evo::IncrementalOrder>("incremental order");
    agree::<evo::WalkNeighbourhood>("walk neighbourhood");
    agree::<morph::SetKind>("set");
    agree::<experiment::ResetPolicy>("reset");
    agree::<experiment::score::NearestMetric>("nearest");
    agree::<experiment::study::Budget>("budget");
    agree::<experiment::study::Comparison>("comparison");
    agree::<experiment::study::Variant>("variant");
    agree::<report::Score>("score");
}

#[test]
fn the_split_rule_the_help_names_is_taken() {
    // `evolve --help` says "strict (reference code) or nonstrict (paper)"; the value's help
    // line says `non-strict`: both parse.
    for name in ["nonstrict", "non-strict"] {
        let args = [
            "generalist",
            "evolve",
            "--task",
            "cartpole",
            "--out",
            "x",
            "--split",
            name,
        ];
        let parsed = generalist_cli::command().try_get_matches_from(args);
        assert!(parsed.is_ok(), "--split {name}: {:?}", parsed.err());
    }
}
