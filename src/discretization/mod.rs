//! The semi-discrete system dy/dt = f(y) on the staggered r-z grid.

pub mod balances;
#[cfg(test)]
mod balances_old;
pub mod grid;
pub mod jacobian;
pub mod operators;
pub mod scalar;
#[cfg(test)]
mod equivalence {
    use super::balances::Model;
    use super::balances_old::Model as Old;
    use super::grid::Grid;
    use super::jacobian::probe_state;
    use super::scalar::Dual;
    use crate::model::Physics;
    use crate::model::closure::Closure;

    #[test]
    fn rhs_bitwise_as_before() {
        for closure in [Closure::Jenkins, Closure::GarzoDufty] {
            for (nr, nz) in [(1, 6), (2, 3), (4, 6), (5, 7)] {
                let physics = Physics {
                    closure,
                    restitution: 0.9,
                    restitution_base: 0.85,
                    restitution_wall: 0.7,
                    vb: 1.2,
                    flux_factor: 1.0,
                    particles: 30.0,
                    mean_free_path_limit: None,
                };
                let new = Model::new(Grid::new(nr, nz, 3.0, 6.0), physics.clone());
                let r = new.regularization;
                let old = Old::new(Grid::new(nr, nz, 3.0, 6.0), physics)
                    .with_vacuum_density(r.vacuum)
                    .with_floors(r.inertia, r.flux);
                let mut y = probe_state(&new);
                if nz > 3 {
                    y[new.grid.n_index(nz - 1, 0)] = 1e-13;
                    y[new.grid.n_index(nz - 2, nr - 1)] = -1e-15;
                }
                let (mut a, mut b) = (vec![0.0; y.len()], vec![0.0; y.len()]);
                new.rhs(&y, &mut a);
                old.rhs(&y, &mut b);
                for k in 0..y.len() {
                    assert_eq!(
                        a[k].to_bits(),
                        b[k].to_bits(),
                        "{closure:?} {nr}x{nz} unknown {k} {:?}: {} vs {}",
                        new.grid.locate(k),
                        a[k],
                        b[k]
                    );
                }
                for seed in 0..3 {
                    let yd: Vec<Dual> = y
                        .iter()
                        .enumerate()
                        .map(|(k, &v)| Dual::new(v, ((k * 7 + seed) % 5) as f64 - 2.0))
                        .collect();
                    let (mut a, mut b) = (
                        vec![Dual::new(0.0, 0.0); y.len()],
                        vec![Dual::new(0.0, 0.0); y.len()],
                    );
                    new.rhs(&yd, &mut a);
                    old.rhs(&yd, &mut b);
                    for k in 0..y.len() {
                        assert_eq!(
                            (a[k].v.to_bits(), a[k].d.to_bits()),
                            (b[k].v.to_bits(), b[k].d.to_bits()),
                            "dual {k}"
                        );
                    }
                }
                let s_new = new.scaled_residual(&y, &a);
                let s_old = old.scaled_residual(&y, &a);
                assert!((s_new - s_old).abs() <= 1e-14 * s_old, "{s_new} {s_old}");
            }
        }
    }
}
