//! Tests of `solver::stability` (kept apart so that the module stays readable).

use super::*;

fn apply_of(a: &Csc) -> impl Fn(&[f64], &mut [f64]) + '_ {
    move |x, out| a.matvec(x, out)
}

/// A block-diagonal matrix of 2 x 2 rotation-scaling blocks [[a, b], [-b, a]]
/// (eigenvalues a +- i b) and a diagonal spanning five decades, shuffled by a
/// permutation so that the blocks are not adjacent: the rightmost eigenvalues, complex
/// and real, to 1e-8.
#[test]
fn arnoldi_finds_the_rightmost_of_blocks_and_a_diagonal() {
    let blocks = [(-0.01, 0.5), (-0.3, 2.0), (-2.0, 7.0), (-50.0, 1.0)];
    let diagonal: Vec<f64> = (0..400)
        .map(|k| -1e-3 * 10f64.powf(5.0 * k as f64 / 399.0))
        .collect();
    let n = 2 * blocks.len() + diagonal.len();
    // a permutation of the unknowns
    let perm: Vec<usize> = (0..n).map(|k| (k * 37) % n).collect();
    assert_eq!(
        {
            let mut p = perm.clone();
            p.sort();
            p
        },
        (0..n).collect::<Vec<_>>()
    );
    let mut e = Vec::new();
    for (b, &(re, im)) in blocks.iter().enumerate() {
        let (p, q) = (perm[2 * b], perm[2 * b + 1]);
        e.extend([(p, p, re), (p, q, im), (q, p, -im), (q, q, re)]);
    }
    for (k, &d) in diagonal.iter().enumerate() {
        let p = perm[2 * blocks.len() + k];
        e.push((p, p, d));
    }
    let a = Csc::from_triplets(n, &e);
    let apply = apply_of(&a);
    let op = Operator {
        matrix: &a,
        apply: &apply,
        deflate: None,
    };
    let mut exact: Vec<c64> = blocks
        .iter()
        .flat_map(|&(re, im)| [c64::new(re, im), c64::new(re, -im)])
        .chain(diagonal.iter().map(|&d| c64::new(d, 0.0)))
        .collect();
    exact.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    let count = 8;
    let (pairs, passes) = eigenpairs(&op, &Options::new(count)).unwrap();
    assert_eq!(pairs.len(), count, "{passes:?}");
    for (p, x) in pairs.iter().zip(&exact) {
        assert!(
            (p.value - x).norm() <= 1e-8 * x.norm(),
            "{:?} against {x:?} ({passes:?})",
            p.value
        );
        assert!(p.residual <= 1e-8 * x.norm(), "{p:?}");
    }
}

/// The 1-D Laplacian with zero-flux ends, (L x)_i = x_(i-1) - 2 x_i + x_(i+1) (ends:
/// -x_i + x_(i+-1)): conservative, with the left null vector 1 and eigenvalues
/// -(2 - 2 cos(pi k / n)), k = 0..n-1. With the null vector deflated, the rightmost
/// are k = 1, 2, ...: clustered near 0 (pi^2 k^2 / n^2) against a spectrum reaching -4.
#[test]
fn arnoldi_drops_the_conserved_mode_of_the_neumann_laplacian() {
    let n = 300;
    let mut e = Vec::new();
    for i in 0..n {
        let mut diag = 0.0;
        if i > 0 {
            e.push((i, i - 1, 1.0));
            diag -= 1.0;
        }
        if i + 1 < n {
            e.push((i, i + 1, 1.0));
            diag -= 1.0;
        }
        e.push((i, i, diag));
    }
    let a = Csc::from_triplets(n, &e);
    let apply = apply_of(&a);
    let ones = vec![1.0; n];
    let op = Operator {
        matrix: &a,
        apply: &apply,
        deflate: Some(&ones),
    };
    let count = 6;
    let (pairs, passes) = eigenpairs(&op, &Options::new(count)).unwrap();
    assert_eq!(pairs.len(), count, "{passes:?}");
    for (k, p) in (1..).zip(&pairs) {
        let exact = -(2.0 - 2.0 * (std::f64::consts::PI * k as f64 / n as f64).cos());
        assert!(
            (p.value.re - exact).abs() <= 1e-8 * exact.abs() && p.value.im.abs() < 1e-12,
            "k = {k}: {:?} against {exact} ({passes:?})",
            p.value
        );
    }
    // without the deflation the zero is the rightmost eigenvalue
    let op = Operator {
        deflate: None,
        ..op
    };
    let (pairs, _) = eigenpairs(&op, &Options::new(2)).unwrap();
    assert!(pairs[0].value.norm() < 1e-10, "{:?}", pairs[0].value);
}
