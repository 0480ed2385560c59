#!/usr/bin/env bash
# Reruns the paper's studies (README, "The paper's studies") and copies the figures shown
# in the README into docs/figures/. About five minutes on a 2-core machine.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release
B=./target/release/vibrobed
F=docs/figures
mkdir -p output "$F"

# Fig. 3: elastic-wall columns, N = 350, 700, 1050, both closures
$B sweep cases/column-n700.toml --vary bed.particles=350,700,1050 \
    --vary model.closure=jenkins,garzo-dufty --jobs 2 --force -q
$B plot output/column-n700-sweep/summary.h5
cp output/column-n700-sweep/summary-bed.particles-model.closure_jenkins-axis-profiles.png "$F/fig3-jenkins.png"
cp output/column-n700-sweep/summary-bed.particles-model.closure_garzo-dufty-axis-profiles.png "$F/fig3-garzo-dufty.png"

# Figs 9-10: the two amplitudes, both closures
$B sweep cases/paper-vb1.14.toml --vary drive.vb=1.14,1.54 \
    --vary model.closure=jenkins,garzo-dufty --jobs 2 --force -q
for f in output/paper-vb1.14-sweep/paper-*.h5; do $B plot "$f" > /dev/null; done
S=output/paper-vb1.14-sweep/paper-vb1.14
cp "$S-drive.vb=1.14-model.closure=jenkins-field.png" "$F/fig9-jenkins.png"
cp "$S-drive.vb=1.14-model.closure=garzo-dufty-field.png" "$F/fig9-garzo-dufty.png"
cp "$S-drive.vb=1.54-model.closure=jenkins-field.png" "$F/fig10-jenkins.png"
cp "$S-drive.vb=1.14-model.closure=jenkins-startup.png" "$F/startup.png"
cp "$S-drive.vb=1.14-model.closure=jenkins-knudsen.png" "$F/knudsen.png"
cp "$S-drive.vb=1.14-model.closure=jenkins-profiles.png" "$F/profiles.png"

# the sidewall restitution, by continuation from the elastic wall
$B sweep cases/paper-vb1.14.toml --vary restitution.wall=1.0,0.9,0.8,0.68,0.5 \
    --continuation --force -q -o output/paper-vb1.14-ew-sweep
$B plot output/paper-vb1.14-ew-sweep/summary.h5
cp output/paper-vb1.14-ew-sweep/summary-restitution.wall.png "$F/ew-sweep.png"

# e = 1 and eb = 1 with the dissipative wall
$B run cases/paper-e1.toml --force -q && $B plot output/paper-e1.h5
$B run cases/paper-eb1.toml --force -q && $B plot output/paper-eb1.h5
cp output/paper-e1-field.png "$F/e1-field.png"
cp output/paper-eb1-field.png "$F/eb1-field.png"

# Figs 13-15: A0* from 0.2 to 0.6 for N = 350, 700, 1050 (a failed point does not stop it)
$B sweep cases/paper-a0.toml --vary drive.a0=0.2,0.3,0.4,0.5,0.6 \
    --vary bed.particles=350,700,1050 --continuation --jobs 2 --force -q || true
$B plot output/paper-a0-sweep/summary.h5
for n in 350 700 1050; do
    cp "output/paper-a0-sweep/summary-drive.a0-bed.particles_$n.png" "$F/a0-n$n.png"
done

# the correction toward the particles (README, "The rarefied top of the bed"): the
# rarefied-viscosity limit at 2.2 d per layer, the vertical conduction limited at 5 L, the
# contact theorem at the walls and exact inelastic losses
$B run cases/paper-vb1.14-rarefied.toml --force -q && $B plot output/paper-vb1.14-rarefied.h5 > /dev/null
cp output/paper-vb1.14-rarefied-field.png "$F/fig9-jenkins-rarefied.png"
$B sweep cases/paper-a0.toml --vary drive.a0=0.2,0.3,0.4,0.5,0.6 \
    --vary bed.particles=350,700,1050 --continuation --jobs 2 --force -q \
    --set model.mean_free_path_limit_per_layer=2.2 --set model.vertical_conduction_limit_ratio=5 \
    --set model.wall_contact=contact-theorem --set model.inelastic_losses=exact \
    -o output/paper-a0-rarefied-sweep || true
$B plot output/paper-a0-rarefied-sweep/summary.h5 > /dev/null
cp output/paper-a0-rarefied-sweep/summary-drive.a0-bed.particles_700.png "$F/a0-n700-rarefied.png"

# accuracy against cost, on the uniform grids (README, "Accuracy")
$B convergence cases/paper-vb1.14-uniform.toml --grids 5x18,10x36,20x72,40x144 --rtol 1e-4,1e-6 --jobs 2
cp output/paper-vb1.14-uniform-convergence.png "$F/work-precision.png"
