//! Expressions nested far beyond any real formula: every recursion path of the parser
//! (parentheses, function calls, unary signs, right-associative `^`) stops at the documented
//! nesting limit with an error at the column where it is exceeded, and long left-associative
//! chains (which the parser reads in a loop) evaluate without recursion. Each case runs in a
//! thread with a small stack, so that a recursion proportional to the input would overflow
//! it (and abort the test process) instead of passing by luck.

use immergrow::scene::expr::{Expr, MAX_NESTING};
use immergrow::scene::{Scene, SceneErrorKind};

/// Far deeper than any stack allows at one frame per level.
const DEEP: usize = 100_000;

/// A stack far too small for `DEEP` recursive frames, ample for `MAX_NESTING` levels.
const SMALL_STACK: usize = 256 * 1024;

/// Runs `f` in a thread with a small stack and returns its result.
fn on_small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(SMALL_STACK)
        .spawn(f)
        .expect("spawning the test thread")
        .join()
        .expect("the test thread finished")
}

/// The parse error of `source`, computed on a small stack.
fn nesting_error(source: String) -> immergrow::scene::ExprError {
    on_small_stack(move || match Expr::parse(&source) {
        Ok(_) => panic!("an expression nested {DEEP} deep was accepted"),
        Err(e) => e,
    })
}

#[track_caller]
fn assert_too_deep(e: &immergrow::scene::ExprError, column: usize) {
    assert!(e.message.contains("nests deeper than"), "{e}");
    assert!(e.message.contains(&MAX_NESTING.to_string()), "{e}");
    assert_eq!(e.column, column, "{e}");
}

#[test]
fn deep_parentheses_are_an_error_at_the_first_level_too_many() {
    let e = nesting_error(format!("{}1{}", "(".repeat(DEEP), ")".repeat(DEEP)));
    // Levels 1..=MAX_NESTING open at columns 1..=MAX_NESTING; the next one is too many.
    assert_too_deep(&e, MAX_NESTING + 1);
}

#[test]
fn deep_function_calls_are_an_error() {
    let e = nesting_error(format!("{}r{}", "sin(".repeat(DEEP), ")".repeat(DEEP)));
    // The `(` of level MAX_NESTING + 1.
    assert_too_deep(&e, 4 * (MAX_NESTING + 1));
    let e = nesting_error(format!("{}r{}", "max(1, ".repeat(DEEP), ")".repeat(DEEP)));
    assert_too_deep(&e, 7 * MAX_NESTING + 4);
}

#[test]
fn long_chains_of_signs_are_an_error() {
    for sign in ["-", "+"] {
        let e = nesting_error(format!("{}1", sign.repeat(DEEP)));
        assert_too_deep(&e, MAX_NESTING + 1);
    }
    let e = nesting_error(format!("{}1", "-+".repeat(DEEP)));
    assert_too_deep(&e, MAX_NESTING + 1);
}

#[test]
fn long_power_towers_are_an_error() {
    // Right-associative: 2^(2^(2^...)), one level per `^`.
    let e = nesting_error(format!("{}2", "2^".repeat(DEEP)));
    // The `^` of level MAX_NESTING + 1.
    assert_too_deep(&e, 2 * (MAX_NESTING + 1));
    let e = nesting_error(format!("{}2", "2^-".repeat(DEEP)));
    assert!(e.message.contains("nests deeper than"), "{e}");
}

#[test]
fn mixed_nesting_counts_every_level() {
    let e = nesting_error(format!("{}x{}", "-abs(2^(".repeat(DEEP), "))".repeat(DEEP)));
    assert!(e.message.contains("nests deeper than"), "{e}");
    assert!(e.column < 10 * MAX_NESTING, "{e}");
}

#[test]
fn nesting_up_to_the_limit_parses_and_evaluates() {
    let value = on_small_stack(|| {
        let parens = Expr::parse(&format!("{}x{}", "(".repeat(MAX_NESTING), ")".repeat(MAX_NESTING)));
        let signs = Expr::parse(&format!("{}x", "-".repeat(MAX_NESTING)));
        let calls = Expr::parse(&format!("{}x{}", "abs(".repeat(MAX_NESTING), ")".repeat(MAX_NESTING)));
        let tower = Expr::parse(&format!("{}1", "1^".repeat(MAX_NESTING)));
        [parens, signs, calls, tower].map(|e| e.map(|e| e.eval([3.0, 0.0, 0.0], 0.0)))
    });
    // An even number of signs gives +x.
    assert_eq!(value, [Ok(3.0), Ok(3.0), Ok(3.0), Ok(1.0)]);
    assert_eq!(MAX_NESTING % 2, 0);
}

#[test]
fn long_left_associative_chains_evaluate_without_recursion() {
    let (sum, difference, product, quotient) = on_small_stack(|| {
        let sum = Expr::parse(&format!("{}1", "1 + ".repeat(DEEP))).map(|e| e.eval([0.0; 3], 0.0));
        let difference = Expr::parse(&format!("{}x", "x - ".repeat(DEEP))).map(|e| e.eval([1.0, 0.0, 0.0], 0.0));
        let product = Expr::parse(&format!("{}r", "r*".repeat(DEEP))).map(|e| e.eval([1.0, 0.0, 0.0], 0.0));
        let quotient = Expr::parse(&format!("{}t", "t/".repeat(DEEP))).map(|e| e.eval([0.0; 3], 1.0));
        (sum, difference, product, quotient)
    });
    assert_eq!(sum, Ok((DEEP + 1) as f64));
    assert_eq!(difference, Ok(1.0 - DEEP as f64));
    assert_eq!(product, Ok(1.0));
    assert_eq!(quotient, Ok(1.0));
}

#[test]
fn a_deep_theta_in_a_scene_is_an_error_at_its_column() {
    let e = on_small_stack(|| {
        let theta = format!("{}1{}", "(".repeat(DEEP), ")".repeat(DEEP));
        Scene::from_toml_str(&format!("[growth]\ntheta = \"{theta}\"\n"), "deep.toml").unwrap_err()
    });
    assert_eq!(
        (e.kind, e.key.as_str(), e.line),
        (SceneErrorKind::Expression, "growth.theta", Some(2))
    );
    // `theta = "` takes 9 columns; the string's column MAX_NESTING + 1 follows.
    assert_eq!(e.column, Some(9 + MAX_NESTING as u32 + 1), "{e}");
    assert!(e.message.contains("nests deeper than"), "{e}");
    // The value is quoted, but shortened.
    assert!(e.value.as_ref().is_some_and(|v| v.len() < 100), "{e:?}");
}
