"""Independent evaluation of both closures at one point, transcribed from the formulas of
docs/model.md (#jenkins-closure, #garzo-dufty-closure, #first-order-cooling).

Run `python3 tests/data/closure_point.py`; its output is pasted into
src/model/closure/tests_point.rs. Written separately from the Rust code, from the formulas.
"""
from math import pi, sqrt

n, T, e = 0.6, 1.9, 0.91
eta = pi * n / 6
g0 = (2 - eta) / (2 * (1 - eta) ** 3)
P = n * T * (1 + 2 * (1 + e) * eta * g0)

# Jenkins (2.10)-(2.16), G = eta g0
G = eta * g0
M = 1 + (9 * pi / 32) * (1 + 5 / (12 * G)) ** 2
kappa = 4 * M * G * P / (sqrt(pi) * (1 + 4 * G) * sqrt(T))
gamma = 24 * (1 - e) * G * P * sqrt(T) / (sqrt(pi) * (1 + 4 * G))
lam = 8 * n * G * sqrt(T) / (3 * sqrt(pi))
mu = (sqrt(pi) / 6) * n * sqrt(T) * (5 / (16 * G) + 1 + 0.8 * (1 + 12 / pi) * G)
print("JENKINS", [P, mu, lam, kappa, gamma])

# Garzo-Dufty
phi, chi = eta, g0
eta0 = 5 / 16 * sqrt(T / pi)
kappa0 = 15 * eta0 / 4
nu0 = n * T / eta0
c = 32 * (1 - e) * (1 - 2 * e * e) / (81 - 17 * e + 30 * e * e * (1 - e))
zeta0 = 5 / 12 * chi * (1 - e * e) * (1 + 3 * c / 32)
p = 1 + 2 * (1 + e) * phi * chi
nu_eta = chi * (1 - (1 - e) ** 2 / 4) * (1 - c / 64)
nu_k = chi / 3 * (1 + e) * (1 + 33 * (1 - e) / 16 + (19 - 3 * e) * c / 1024)
lams = 128 / (5 * pi) * phi**2 * chi * (1 + e) * (1 - c / 32)
muk = (1 - 0.4 * (1 + e) * (1 - 3 * e) * phi * chi) / (nu_eta - zeta0 / 2)
mus = muk * (1 + 0.8 * phi * chi * (1 + e)) + 0.6 * lams
kk = (2 / 3) * (1 + (1 + p) * c / 2 + 0.6 * phi * chi * (1 + e) ** 2
                * (2 * e - 1 + ((1 + e) / 2 - 5 / (3 * (1 + e))) * c)) / (nu_k - 2 * zeta0)
ks = kk * (1 + 1.2 * phi * chi * (1 + e)) + 256 / (25 * pi) * phi**2 * chi * (1 + e) * (1 + 7 * c / 32)
# derivatives by central differences, independently of the analytic form used in Rust
h = 1e-5
def g0f(x):
    return (2 - x) / (2 * (1 - x) ** 3)
def pf(x):
    return 1 + 2 * (1 + e) * x * g0f(x)
from math import log
dlnchi = (log(g0f(phi + h)) - log(g0f(phi - h))) / (2 * h)
dlnp = (log(pf(phi + h)) - log(pf(phi - h))) / (2 * h)
mek = 2 / (2 * nu_k - 3 * zeta0) * ((1 + phi * dlnchi) * zeta0 * kk + p / 3 * (1 + phi * dlnp) * c
      - 0.8 * phi * chi * (1 + phi / 2 * dlnchi) * (1 + e) * (e * (1 - e) + (4 / 3 + e * (1 - e)) * c / 4))
mes = mek * (1 + 1.2 * phi * chi * (1 + e))
# first-order cooling (docs/model.md#first-order-cooling), sink (3/2) n T zeta_U div u
nu_r = (1 + e) / 48 * chi * (128 - 96 * e + 15 * e**2 - 15 * e**3
                             + c / 64 * (15 * e**3 - 15 * e**2 + 498 * e - 434))
alpha = 3 / 8 * (1 + e) * ((1 - e) * (5 * e**2 + 4 * e - 1)
                           + c / 12 * (159 * e + 3 * e**2 - 19 * e - 15 * e**3))
c_D = ((2 / 45) * alpha * 6 * phi * chi + (p - 1) * (2 / 3 - e) * c) / (
    zeta0 / 2 + nu_r + 5 * c / 64 * (1 + 3 * c / 64) * chi * (1 - e**2))
zeta_U = -(1 - e) * (p - 1) + 5 / 32 * (1 - e**2) * (1 + 3 * c / 64) * chi * c_D
print("GARZO_DUFTY", [P, eta0 * mus, eta0 * lams, kappa0 * ks, 1.5 * n * T * nu0 * zeta0,
                      T * kappa0 * mes / n, 1.5 * n * T * zeta_U])
