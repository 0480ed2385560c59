//! Reference values at (n, T, e) = (0.6, 1.9, 0.91), printed by the independent Python
//! transcription `tests/data/closure_point.py` (its mu_e uses finite-difference
//! derivatives of g0 and p, accurate to about 1e-10).

/// P, mu, lambda, kappa, gamma.
pub const JENKINS: [f64; 5] = [
    4.7146605456422614,
    1.1105950212946472,
    1.0213825633399378,
    4.4498625839799075,
    1.5176857832946316,
];
/// P, mu, lambda, kappa, gamma, mu_e, gamma_div.
pub const GARZO_DUFTY: [f64; 7] = [
    4.7146605456422614,
    1.0398578788377906,
    0.9762704274604952,
    4.080363409327221,
    1.4972470986391224,
    0.7972469901621012,
    -0.4805853576323996,
];
