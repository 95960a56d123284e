//! The claims of the joint, body, updates and width studies (Sec. IV-A "Joint policy
//! and body-aware comparison", Sec. IV "Hidden object and vehicle configuration"),
//! declared with the paper's printed numbers and a band before any run (issue 23),
//! and graded from what each study measures with `sim`'s rule (`grade`): changes
//! ±35 %, lengths ±40 %, counts within one (a claim about every case needs every
//! case), counts with no direction within one, qualitative orderings hold or not.

use super::grade::{self, count_band_for, Band, Grade, Graded, COST_BAND, LENGTH_BAND};
use super::report::{f, pct, sm, sp};
use std::fmt::Write as _;

/// What the paper prints for a claim.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Paper {
    /// A relative change of `new` against `old`, graded in % (±35 %).
    Change(f64, f64),
    /// A difference `a − b`, m (±40 %).
    Diff(f64, f64),
    /// A count out of the cases measured (within one; all of them: within 0).
    Count(f64),
    /// Every case (the paper's own number of cases): ours must be every case too.
    All(f64),
    /// A count with no direction (within one).
    Tally(f64),
    /// A qualitative ordering the paper gives no number for.
    Holds,
}

impl Paper {
    /// The paper's value on the graded scale, given the number of cases we measured
    /// (a claim about every case is graded as all `n` of ours).
    pub(crate) fn value(self, n: usize) -> f64 {
        match self {
            Paper::Change(new, old) => pct(new, old),
            Paper::Diff(a, b) => a - b,
            Paper::Count(k) | Paper::Tally(k) => k,
            Paper::All(_) => n as f64,
            Paper::Holds => 1.0,
        }
    }

    /// The band the claim is graded in, given the number of cases we measured.
    pub(crate) fn band(self, n: usize) -> Band {
        match self {
            Paper::Change(..) => COST_BAND,
            Paper::Diff(..) => LENGTH_BAND,
            Paper::Count(k) => count_band_for(k, n),
            Paper::All(_) => Band::Count { n, within: 0 },
            Paper::Tally(_) => Band::Tally { within: 1 },
            Paper::Holds => Band::Holds,
        }
    }

    /// The paper's value in words.
    fn words(self) -> String {
        match self {
            Paper::Change(new, old) => format!("{} ({new} vs {old})", sp(pct(new, old))),
            Paper::Diff(a, b) => format!("{} ({a} vs {b} m)", sm(a - b, "m")),
            Paper::Count(k) | Paper::Tally(k) => format!("{k:.0}"),
            Paper::All(k) => format!("{k:.0} of {k:.0}"),
            Paper::Holds => "holds".to_string(),
        }
    }
}

/// One declared claim.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Declared {
    /// Stable id.
    pub id: &'static str,
    /// The paper's words.
    pub text: &'static str,
    /// The paper's number.
    pub paper: Paper,
}

const fn claim(id: &'static str, paper: Paper, text: &'static str) -> Declared {
    Declared { id, text, paper }
}

use Paper::{All, Change, Count, Diff, Holds, Tally};

/// The joint-policy bank (216 queries).
pub(crate) const JOINT: [Declared; 13] = [
    claim(
        "J1",
        All(216.0),
        "all 216 joint-policy queries reach exact goals with complete coverage",
    ),
    claim(
        "J2",
        Change(0.0576, 0.0830),
        "w_s 4, 6°/6°: surface cost, VCTP vs Center surface",
    ),
    claim(
        "J3",
        Change(0.0576, 0.0706),
        "w_s 4, 6°/6°: surface cost, VCTP vs Heading average",
    ),
    claim(
        "J4",
        Change(0.0706, 0.0830),
        "w_s 4, 6°/6°: surface cost, Heading average vs Center surface",
    ),
    claim(
        "J5",
        Diff(27.60, 24.00),
        "w_s 4, 6°/6°: length, VCTP vs Center surface",
    ),
    claim(
        "J6",
        Diff(27.60, 25.46),
        "w_s 4, 6°/6°: length, VCTP vs Heading average",
    ),
    claim(
        "J7",
        Diff(25.46, 24.00),
        "w_s 4, 6°/6°: length, Heading average vs Center surface",
    ),
    claim(
        "J8",
        Count(8.0),
        "VCTP improves all eight maps against center sampling",
    ),
    claim("J9", Count(6.0), "and six against heading averaging"),
    claim(
        "J10",
        Holds,
        "but turn cost is higher (Ḡ above Center surface's)",
    ),
    claim(
        "J11",
        Holds,
        "but turn cost is higher (Ḡ above Heading average's)",
    ),
    claim(
        "J12",
        Change(0.0393, 0.0474),
        "nominal angles, w_s 16: Heading average's surface cost vs VCTP's (lower)",
    ),
    claim(
        "J13",
        Change(0.0685, 0.0465),
        "nominal angles, w_s 16: Heading average's attitude cost vs VCTP's (higher)",
    ),
];

/// The body-aware comparison (648 queries).
pub(crate) const BODY: [Declared; 14] = [
    claim(
        "B1",
        All(648.0),
        "all 648 body-aware queries reach exact goals",
    ),
    claim(
        "B2",
        Change(0.0591, 0.0576),
        "tight angles: surface cost, Body cost + contacts (1, 1) vs VCTP w_a 4",
    ),
    claim(
        "B3",
        Change(0.00146, 0.01294),
        "tight angles: attitude cost, Body cost + contacts (1, 1) vs VCTP w_a 4",
    ),
    claim(
        "B4",
        Diff(27.68, 27.60),
        "tight angles: length, Body cost + contacts (1, 1) vs VCTP w_a 4",
    ),
    claim(
        "B5",
        All(3.0),
        "neither formulation dominates mean length, surface and attitude cost (each allowance)",
    ),
    claim(
        "B6",
        Count(6.0),
        "contacts lower the body formulation's mean surface cost at six of nine settings (20°/15°)",
    ),
    claim("B7", Count(4.0), "… at four of nine settings (20°/6°)"),
    claim("B8", Count(4.0), "… at four of nine settings (6°/6°)"),
    claim(
        "B9",
        Count(0.0),
        "the rest tie: no setting's mean surface cost rises with contacts (of 27)",
    ),
    claim(
        "B10",
        Count(7.0),
        "tight angles, (1, 1): contacts improve seven maps vs center sampling",
    ),
    claim(
        "B11",
        Diff(27.68, 24.00),
        "tight angles, (1, 1): contacts add 3.68 m on average",
    ),
    claim(
        "B12",
        Count(3.0),
        "nominal limits, (1, 1): three maps improve with contacts",
    ),
    claim(
        "B13",
        Count(5.0),
        "nominal limits, (1, 1): five maps worsen",
    ),
    claim(
        "B14",
        Holds,
        "nominal limits, (1, 1): despite the lower mean surface cost with contacts",
    ),
];

/// Selective updates and the controlled reveal.
pub(crate) const UPDATES: [Declared; 10] = [
    claim(
        "U1",
        All(474.0),
        "selective and full evaluation agree in all comparisons",
    ),
    claim(
        "U2",
        Change(33.9, 100.0),
        "under E, selective evaluation recomputes 66.1 % fewer cells",
    ),
    claim(
        "U3",
        Change(0.118, 0.194),
        "median field compilation, selective vs full (0.118 vs 0.194 s)",
    ),
    claim(
        "U4",
        Tally(36.0),
        "controlled reveal: 36 of 54 cases have no initial route",
    ),
    claim("U5", Tally(3.0), "three routes are retained"),
    claim("U6", Tally(15.0), "15 are withdrawn and repaired"),
    claim("U7", All(15.0), "all repairs reach the exact goal"),
    claim(
        "U8",
        All(15.0),
        "with identical paths from retained and fresh graphs",
    ),
    claim(
        "U9",
        All(54.0),
        "selective support evaluation preserves these outcomes (selective = full after each reveal)",
    ),
    claim(
        "U10",
        All(15.0),
        "the controlled repairs have no assessed violations",
    ),
];

/// The vehicle width sweep.
pub(crate) const WIDTH: [Declared; 3] = [
    claim(
        "W1",
        All(48.0),
        "widths 1.4–2.6 m reach the goal under all six pitch policies before and after the reveal",
    ),
    claim(
        "W2",
        Diff(37.17, 33.38),
        "at nominal pitch, post-reveal length grows from 33.38 to 37.17 m between 1.4 and 2.6 m",
    ),
    claim(
        "W3",
        All(12.0),
        "the 3.0 m envelope rejects the fixed start in all twelve queries",
    ),
];

/// What a study measured for one claim.
#[derive(Debug, Clone)]
pub(crate) struct Measured {
    /// Our value on the graded scale.
    pub ours: f64,
    /// Cases (maps, settings, queries) the value is out of.
    pub n: usize,
    /// Our value in words.
    pub words: String,
}

impl Measured {
    /// A relative change of `new` against `old`, %.
    pub(crate) fn change(new: f64, old: f64, digits: usize) -> Self {
        Self {
            ours: pct(new, old),
            n: 0,
            words: format!(
                "{} ({} vs {})",
                sp(pct(new, old)),
                f(new, digits),
                f(old, digits)
            ),
        }
    }

    /// A difference a − b, m.
    pub(crate) fn diff(a: f64, b: f64) -> Self {
        Self {
            ours: a - b,
            n: 0,
            words: format!("{} ({} vs {} m)", sm(a - b, "m"), f(a, 2), f(b, 2)),
        }
    }

    /// `k` of `n` cases, with remarks.
    pub(crate) fn count(k: usize, n: usize, more: &str) -> Self {
        Self {
            ours: k as f64,
            n,
            words: format!("{k} of {n}{more}"),
        }
    }

    /// A qualitative claim: whether it holds, and what was measured.
    pub(crate) fn holds(holds: bool, words: String) -> Self {
        Self {
            ours: if holds { 1.0 } else { 0.0 },
            n: 0,
            words,
        }
    }
}

/// Grades one declared claim. `why` explains a result that is not reproduced (may be
/// empty); direction-only changes get the ratio ours / paper.
pub(crate) fn grade_one(d: &Declared, m: &Measured, why: &str) -> Graded {
    let band = d.paper.band(m.n);
    let paper = d.paper.value(m.n);
    let g = grade::grade(paper, m.ours, band);
    let ratio = match (g, d.paper) {
        (Grade::DirectionOnly, Change(..) | Diff(..)) if paper != 0.0 => {
            format!("ours / paper = {:.2}", m.ours / paper)
        }
        _ => String::new(),
    };
    let note = match (g, ratio.is_empty(), why.is_empty()) {
        (Grade::Reproduced, ..) => String::new(),
        (_, _, true) => ratio,
        (_, true, false) => why.to_string(),
        (_, false, false) => format!("{ratio}; {why}"),
    };
    Graded {
        id: d.id,
        claim: d.text.to_string(),
        paper: d.paper.words(),
        ours: m.words.clone(),
        band: grade::band_words(band),
        grade: g,
        note,
    }
}

/// Grades every declared claim of a study: `measure(id)` gives our value and why a
/// miss happens; a claim the study did not measure is not reproduced.
pub(crate) fn grade_all(
    decl: &[Declared],
    measure: impl Fn(&str) -> Option<(Measured, String)>,
) -> Vec<Graded> {
    decl.iter()
        .map(|d| match measure(d.id) {
            Some((m, why)) => grade_one(d, &m, &why),
            None => grade_one(
                d,
                &Measured {
                    ours: f64::NAN,
                    n: 0,
                    words: "not measured".to_string(),
                },
                "",
            ),
        })
        .collect()
}

/// The graded section of a study's report: the tally, the verdict table, and the
/// by-construction and calibration tables when there are any.
pub(crate) fn section(
    graded: &[Graded],
    bc: &[grade::ByConstruction],
    calib: &[grade::Calibration],
) -> String {
    let (r, d, n) = grade::tally(graded);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Graded verdicts\n\n{r} reproduced, {d} direction only, {n} not reproduced (of {}); {} by construction and {} calibration rows are listed apart and not counted. Bands as in `sim` (declared in `tools/src/experiments/grade.rs` and, with the paper's numbers, `declared.rs`): changes {}; lengths {}; counts within one (a claim about every case needs every case); tallies {}; orderings {}.\n\n{}",
        graded.len(),
        bc.len(),
        calib.len(),
        grade::band_words(COST_BAND),
        grade::band_words(LENGTH_BAND),
        grade::band_words(Band::Tally { within: 1 }),
        grade::band_words(Band::Holds),
        grade::render_graded(graded)
    );
    if !bc.is_empty() {
        let _ = writeln!(
            md,
            "## By construction (not counted)\n\n{}",
            grade::render_by_construction(bc)
        );
    }
    if !calib.is_empty() {
        let _ = writeln!(
            md,
            "## Calibration (not counted)\n\n{}",
            grade::render_calibration(calib)
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    fn find<'a>(decl: &'a [Declared], id: &str) -> &'a Declared {
        decl.iter().find(|d| d.id == id).unwrap()
    }

    #[test]
    fn ids_are_unique_and_paper_values_are_the_printed_ones() {
        let all: Vec<&Declared> = JOINT
            .iter()
            .chain(&BODY)
            .chain(&UPDATES)
            .chain(&WIDTH)
            .collect();
        let mut ids: Vec<&str> = all.iter().map(|d| d.id).collect();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), all.len());
        let v = |decl: &[Declared], id: &str| find(decl, id).paper.value(8);
        assert!((v(&UPDATES, "U2") - -66.1).abs() < 1e-9);
        assert!((v(&JOINT, "J2") - -30.60).abs() < 0.01);
        assert!((v(&JOINT, "J13") - 47.31).abs() < 0.01);
        assert!((v(&BODY, "B11") - 3.68).abs() < 1e-9);
        assert!((v(&WIDTH, "W2") - 3.79).abs() < 1e-9);
        assert_eq!(v(&UPDATES, "U1"), 8.0); // every case: all of ours
    }

    #[test]
    fn updates_claim_needs_the_papers_reduction_not_any_reduction() {
        let u2 = find(&UPDATES, "U2");
        let g = |frac: f64| grade_one(u2, &Measured::change(frac, 100.0, 1), "").grade;
        // 66.1 % fewer ± 35 %: 33.9 % recomputed reproduces, and the band is
        // [−89.235 %, −42.965 %] of change.
        assert_eq!(g(33.9), Grade::Reproduced);
        assert_eq!(g(100.0 - 89.235), Grade::Reproduced);
        assert_eq!(g(100.0 - 42.965), Grade::Reproduced);
        // Any reduction is not enough: a 10 % reduction, or our 89.6 %, is direction
        // only; recomputing everything (or more) is not reproduced.
        assert_eq!(g(90.0), Grade::DirectionOnly);
        assert_eq!(g(100.0 - 42.9), Grade::DirectionOnly);
        assert_eq!(g(10.4), Grade::DirectionOnly);
        assert_eq!(g(100.0), Grade::NotReproduced);
        assert_eq!(g(120.0), Grade::NotReproduced);
        let note = grade_one(u2, &Measured::change(10.4, 100.0, 1), "").note;
        assert!(note.starts_with("ours / paper = 1.36"), "{note}");
    }

    #[test]
    fn every_case_claims_and_counts() {
        use Grade::{DirectionOnly as D, NotReproduced as N, Reproduced as R};
        // (study, id, ours k of n, grade)
        let cases: [(&[Declared], &str, usize, usize, Grade); 17] = [
            // Every case needs every case: 215 of 216 is direction only, half not.
            (&JOINT, "J1", 216, 216, R),
            (&JOINT, "J1", 215, 216, D),
            (&JOINT, "J1", 100, 216, N),
            // The paper's 474 comparisons, our 408: graded against ours, all of them.
            (&UPDATES, "U1", 408, 408, R),
            // Six of eight within one; the every-map J8 needs all eight.
            (&JOINT, "J9", 5, 8, R),
            (&JOINT, "J9", 2, 8, N),
            (&JOINT, "J8", 7, 8, D),
            (&JOINT, "J8", 5, 8, D),
            // Four of nine is a minority: seven of nine is on the other side.
            (&BODY, "B7", 5, 9, R),
            (&BODY, "B7", 7, 9, N),
            (&BODY, "B7", 2, 9, D),
            (&BODY, "B7", 0, 9, N),
            (&JOINT, "J9", 0, 8, N),
            // "The rest tie": one rise of 27 is within one.
            (&BODY, "B9", 1, 27, R),
            (&BODY, "B9", 3, 27, N),
            // A tally has no side: 0 retained against the paper's 3 is not reproduced.
            (&UPDATES, "U5", 0, 54, N),
            (&UPDATES, "U5", 2, 54, R),
        ];
        for (decl, id, k, n, want) in cases {
            let got = grade_one(find(decl, id), &Measured::count(k, n, ""), "").grade;
            assert_eq!(got, want, "{id}: {k} of {n}");
        }
    }

    #[test]
    fn changes_lengths_orderings_and_notes() {
        // B2: +2.60 % ± 35 % is [+1.69, +3.51] %.
        let b2 = find(&BODY, "B2");
        let g = |new, old| grade_one(b2, &Measured::change(new, old, 4), "").grade;
        assert_eq!(g(0.0591, 0.0576), Grade::Reproduced);
        assert_eq!(g(0.0666, 0.0658), Grade::DirectionOnly); // +1.2 %
                                                             // No change has no sign.
        assert_eq!(g(0.0576, 0.0576), Grade::NotReproduced);
        // W2: +3.79 m ± 40 % is [2.274, 5.306] m.
        let w2 = find(&WIDTH, "W2");
        let l = |a, b| grade_one(w2, &Measured::diff(a, b), "").grade;
        assert_eq!(l(34.3, 32.0), Grade::Reproduced);
        assert_eq!(l(32.25, 31.95), Grade::DirectionOnly);
        assert_eq!(l(31.95, 32.25), Grade::NotReproduced);
        let j10 = find(&JOINT, "J10");
        let held = grade_one(j10, &Measured::holds(true, "x".into()), "why");
        assert_eq!(held.grade, Grade::Reproduced);
        assert!(held.note.is_empty());
        let missed = grade_one(j10, &Measured::holds(false, "x".into()), "because");
        assert_eq!(
            (missed.grade, missed.note.as_str()),
            (Grade::NotReproduced, "because")
        );
        let d = grade_one(w2, &Measured::diff(32.25, 31.95), "open ground");
        assert_eq!(d.note, "ours / paper = 0.08; open ground");
        // Not measured is not reproduced.
        let gs = grade_all(&WIDTH, |id| {
            (id == "W1").then(|| (Measured::count(48, 48, ""), String::new()))
        });
        assert_eq!(
            gs.iter().map(|g| g.grade).collect::<Vec<_>>(),
            [
                Grade::Reproduced,
                Grade::NotReproduced,
                Grade::NotReproduced
            ]
        );
        let md = section(&gs, &[], &[]);
        assert!(md.contains("1 reproduced, 0 direction only, 2 not reproduced (of 3)"));
        assert!(md.contains("| W2 |") && md.contains("not measured"));
    }
}
