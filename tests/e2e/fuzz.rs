//! A fuzz harness on the stable toolchain: proptest drives the scenario
//! parser and validator and the replay reader with mutated and random
//! inputs, a fixed number of cases each (`CASES_*`), and checks that every
//! input is either accepted or rejected with an error that names where the
//! problem is — never a panic (proptest reports a panic as a failure, with
//! the shrunk input).
//!
//! Scenario mutations start from every built-in scenario's TOML text: a
//! number replaced by an extreme or odd value (±0, ±1e308, ±1e300, 1e200,
//! values around the magnitude limit 1e150, 1e-308, 1e-300, NaN, ±inf, a
//! huge integer, a negative count), a line deleted or duplicated, the
//! text cut at a byte, or random bytes inserted. Replay files are random
//! lines of numbers, words, separators and blanks.
//!
//! The random seed is fixed (so CI is repeatable); explore others with
//! `FUZZ_SEED=<u64> cargo test --profile ci-test -p tests --test e2e fuzz`, and
//! more cases with `PROPTEST_CASES`.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// The seed of the harness: `FUZZ_SEED` or a fixed default.
fn seed() -> RngSeed {
    RngSeed::Fixed(std::env::var("FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(20261216))
}

fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}
use sim::Scenario;
use sim::scenario::{EstimatorSpec, ScenarioError};

/// Cases of the scenario harness run by `cargo test` (CI).
pub const CASES_SCENARIO: u32 = 1500;
/// Cases of the replay harness run by `cargo test` (CI).
pub const CASES_REPLAY: u32 = 800;

const ODD: &[&str] = &[
    "0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-308",
    "nan",
    "inf",
    "-inf",
    "18446744073709551615",
    "-1",
    "100000",
    "3",
    "0.5",
    "1e9",
    "\"x\"",
    "[]",
    "[1.0]",
    "{}",
    "true",
    // Magnitudes around the limits of `sim::experiment::MAGNITUDE_LIMIT`
    // (1e150) and of products (1e300), which must be field errors of
    // `prepare`, never an overflow offline.
    "1e300",
    "-1e300",
    "1e200",
    "1.1e150",
    "1e150",
    "9e149",
    "1e-300",
];

#[derive(Debug, Clone)]
enum Mutation {
    Number { nth: usize, odd: usize },
    DeleteLine(usize),
    DuplicateLine(usize),
    Truncate(usize),
    Insert { at: usize, bytes: Vec<u8> },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (0usize..400, 0..ODD.len()).prop_map(|(nth, odd)| Mutation::Number { nth, odd }),
        1 => (0usize..200).prop_map(Mutation::DeleteLine),
        1 => (0usize..200).prop_map(Mutation::DuplicateLine),
        1 => (0usize..8000).prop_map(Mutation::Truncate),
        1 => (0usize..8000, prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
    ]
}

/// Byte offsets of the numbers of a TOML text (outside comments).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        let b = code.as_bytes();
        let mut i = 0;
        while i < b.len() {
            let start_ok = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
            if start_ok
                && (b[i].is_ascii_digit()
                    || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)))
            {
                let s = i;
                i += 1;
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b"._-+".contains(&b[i])) {
                    i += 1;
                }
                out.push((offset + s, offset + i));
            } else {
                i += 1;
            }
        }
        offset += line.len();
    }
    out
}

fn apply(text: &str, m: &Mutation) -> String {
    match m {
        Mutation::Number { nth, odd } => {
            let nums = numbers(text);
            if nums.is_empty() {
                return text.to_owned();
            }
            let (s, e) = nums[nth % nums.len()];
            format!("{}{}{}", &text[..s], ODD[*odd], &text[e..])
        }
        Mutation::DeleteLine(_) | Mutation::DuplicateLine(_) if text.lines().next().is_none() => {
            text.to_owned()
        }
        Mutation::DeleteLine(i) => {
            let lines: Vec<&str> = text.lines().collect();
            let k = i % lines.len();
            lines
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != k)
                .map(|(_, l)| *l)
                .collect::<Vec<_>>()
                .join("\n")
        }
        Mutation::DuplicateLine(i) => {
            let lines: Vec<&str> = text.lines().collect();
            let k = i % lines.len();
            let mut v = lines.clone();
            v.insert(k, lines[k]);
            v.join("\n")
        }
        Mutation::Truncate(at) => {
            let mut at = at % (text.len() + 1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            text[..at].to_owned()
        }
        Mutation::Insert { at, bytes } => {
            let mut b = text.as_bytes().to_vec();
            let at = at % (b.len() + 1);
            b.splice(at..at, bytes.iter().copied());
            String::from_utf8_lossy(&b).into_owned()
        }
    }
}

/// What a rejected scenario must say: where (a field, a line, a file).
fn explains(e: &ScenarioError) -> bool {
    let msg = e.to_string();
    !msg.is_empty()
        && (e.field().is_some() || matches!(e, ScenarioError::Parse { .. }) || msg.contains(':'))
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(CASES_SCENARIO),
        failure_persistence: None,
        rng_seed: seed(),
        ..ProptestConfig::default()
    })]

    /// Mutated built-in scenarios are accepted or rejected with a located
    /// error, and an accepted one passes every check `simulate` makes
    /// before it starts (sizes, sets, the estimator) without panicking.
    #[test]
    fn mutated_scenarios_never_panic(which in 0usize..3, muts in prop::collection::vec(mutation(), 1..4)) {
        let name = ["paper", "paper-scaled", "paper-scaled-cost"][which];
        let mut text = Scenario::builtin_toml(name).unwrap().to_owned();
        for m in &muts {
            text = apply(&text, m);
        }
        match Scenario::from_toml_str(&text) {
            Ok(s) => {
                prop_assert!(s.validate().is_ok());
                let _ = s.tables_bytes_estimate();
                let _ = s.trace_bytes_estimate();
                prop_assert!(s.state_set().is_ok() && s.input_set().is_ok() && s.z_set().is_ok());
                // Validation is `prepare`: accepted means prepared, with every
                // typed part (the configuration, the plant, the estimator).
                let exp = s.prepare();
                prop_assert!(exp.is_ok(), "accepted but not prepared");
                if let Ok(exp) = exp {
                    prop_assert!(exp.plant().is_finite());
                }
            }
            Err(e) => prop_assert!(explains(&e), "unlocated error: {e}"),
        }
    }
}

#[derive(Debug, Clone)]
enum Token {
    Num(f64),
    Word(&'static str),
}

fn token() -> impl Strategy<Value = Token> {
    prop_oneof![
        6 => (-1.2f64..1.2).prop_map(Token::Num),
        1 => prop::sample::select(vec![f64::NAN, f64::INFINITY, -0.0, 1e300, 5e-324]).prop_map(Token::Num),
        1 => prop::sample::select(vec!["e1", "x", "", " ", "1..2", "0x1", "--1", "1e", "NaN", "# c", ";", "\t"]).prop_map(Token::Word),
    ]
}

fn render(lines: &[Vec<Token>], sep: &str) -> String {
    lines
        .iter()
        .map(|l| {
            l.iter()
                .map(|t| match t {
                    Token::Num(v) => format!("{v}"),
                    Token::Word(w) => (*w).to_owned(),
                })
                .collect::<Vec<_>>()
                .join(sep)
        })
        .collect::<Vec<_>>()
        .join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(CASES_REPLAY),
        failure_persistence: None,
        rng_seed: seed(),
        ..ProptestConfig::default()
    })]

    /// Random replay files: the reader accepts exactly the files whose rows
    /// have 4 finite values of ∞-norm ≤ 1 (after at most one header) and at
    /// least `steps` rows, and names the file in every rejection.
    #[test]
    fn random_replay_files_never_panic(
        lines in prop::collection::vec(prop::collection::vec(token(), 0..6), 0..12),
        sep in prop::sample::select(vec![",", ", ", ";", " "]),
        steps in 1usize..10,
    ) {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let path = dir.join("errors.csv");
        std::fs::write(&path, render(&lines, sep)).unwrap();
        let spec = EstimatorSpec::Replay { path: path.clone() };
        match sim::estimator::Estimator::new(&spec, polytope::Norm::Inf, 4, 1, steps) {
            Ok(mut est) => {
                for _ in 0..steps {
                    let e = est.next_normalized();
                    prop_assert!(e.iter().all(|v| v.is_finite() && v.abs() <= 1.0 + 1e-9));
                }
            }
            Err(e) => {
                let msg = format!("{e}");
                prop_assert!(msg.contains("errors.csv"), "the error does not name the file: {msg}");
            }
        }
    }
}

/// The harness finds what it is meant to find: the mutations change the
/// text, and some mutated scenarios are accepted while others are rejected.
#[test]
fn mutations_exercise_both_outcomes() {
    let text = Scenario::builtin_toml("paper-scaled").unwrap();
    assert!(numbers(text).len() > 50);
    let (mut ok, mut bad) = (0, 0);
    for nth in 0..numbers(text).len() {
        let t = apply(text, &Mutation::Number { nth, odd: 5 });
        assert_ne!(t, text);
        match Scenario::from_toml_str(&t) {
            Ok(_) => ok += 1,
            Err(_) => bad += 1,
        }
    }
    assert!(ok > 0 && bad > 0, "ok {ok}, bad {bad}");
}
