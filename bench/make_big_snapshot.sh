#!/bin/bash
# Makes a large, real-shaped LIGGGHTS 3.8 snapshot for the side-by-side benchmarks (issue 8):
# a periodic frictional packing of N bidisperse spheres (default 27000, about 85k contacts),
# compressed quickly from a random loose insertion and relaxed briefly, then dumped once as
#   dump custom: id type x y z ix iy iz vx vy vz fx fy fz omegax omegay omegaz radius mass
#   dump local of compute pair/gran/local with all 11 keywords (35 columns, %.17g).
# It is the periodic3d fixture scaled up (fixtures/liggghts/periodic3d/in.periodic3d), with a
# larger timestep and a shorter protocol so that it takes a few minutes, not hours.
#
# Usage: bench/make_big_snapshot.sh [OUT_DIR] [N] [PHI_FINAL]
#   OUT_DIR   default target/bench-data (never committed)
#   N         spheres (default 27000)
#   PHI_FINAL volume fraction the box is compressed to (default 0.70: about 3.17 contacts per sphere)
# Writes OUT_DIR/big.particles, OUT_DIR/big.contacts, OUT_DIR/in.big, OUT_DIR/log.big.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/target/bench-data}"
n="${2:-27000}"
phi="${3:-0.70}"
compress_steps="${COMPRESS_STEPS:-3000}"
relax_steps="${RELAX_STEPS:-1000}"
mkdir -p "$out"
cd "$out"

# Box edges: insertion at volume fraction 0.30, compression to PHI_FINAL. Radii 1.0 and 1.2 mm,
# half and half by number.
read -r l0 l1 < <(python3 -c "
import math
n=$n; vp=4/3*math.pi*(0.001**3+0.0012**3)/2*n
print(f'{(vp/0.30)**(1/3):.6g} {(vp/$phi)**(1/3):.6g}')")

fmt_p='"%d %d %.17g %.17g %.17g %d %d %d'
for _ in $(seq 11); do fmt_p="$fmt_p %.17g"; done
fmt_p="$fmt_p\""
cols=""; fmt_c='"'
for k in $(seq 35); do
  cols="$cols c_cpgl[$k]"   # c_cpgl[*] is refused by dump local in 3.8.0
  fmt_c="$fmt_c%.17g"; [ "$k" -lt 35 ] && fmt_c="$fmt_c "
done
fmt_c="$fmt_c\""

cat > in.big <<IN
# granavg bench: large periodic frictional packing (LIGGGHTS 3.8.0), made by bench/make_big_snapshot.sh
atom_style granular
atom_modify map array
boundary p p p
newton off
communicate single vel yes
units si
region box block 0 $l0 0 $l0 0 $l0 units box
create_box 1 box
neighbor 0.0004 bin
neigh_modify delay 0
fix m1 all property/global kn peratomtypepair 1 1000
fix m2 all property/global kt peratomtypepair 1 500
fix m3 all property/global gamman peratomtypepair 1 0
fix m4 all property/global gammat peratomtypepair 1 0
fix m5 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hooke/stiffness tangential history
pair_coeff * *
# collision time of two small spheres pi sqrt(m_eff/k_n) = 2.3e-4 s: about 15 steps
timestep 1.5e-5
fix pts1 all particletemplate/sphere 15485863 atom_type 1 density constant 2500 radius constant 0.001
fix pts2 all particletemplate/sphere 15485867 atom_type 1 density constant 2500 radius constant 0.0012
fix pdd all particledistribution/discrete 32452843 2 pts1 0.5 pts2 0.5
fix ins all insert/pack seed 32452867 distributiontemplate pdd insert_every once overlapcheck yes all_in yes particles_in_region $n region box
fix integr all nve/sphere
fix visc all viscous 0.002
compute cpgl all pair/gran/local pos vel id force force_normal force_tangential torque history contactArea delta contactPoint
compute pv all pressure thermo_temp virial
compute cn all contact/atom
compute ncont all reduce sum c_cn
variable nc equal c_ncont/2
thermo_style custom step atoms ke vol v_nc c_pv[1] c_pv[2] c_pv[3] c_pv[4] c_pv[5] c_pv[6]
thermo_modify format float %.17g norm no
thermo 500
run 1
unfix ins
# affine compression (remap x) to the final volume fraction, then a short relaxation
fix comp all deform 1 x final 0 $l1 y final 0 $l1 z final 0 $l1 remap x
run $compress_steps
unfix comp
run $relax_steps
dump dp all custom 1 big.particles id type x y z ix iy iz vx vy vz fx fy fz omegax omegay omegaz radius mass
dump_modify dp format $fmt_p
dump dc all local 1 big.contacts$cols
dump_modify dc format $fmt_c
run 0
IN

start=$(date +%s)
liggghts -in in.big -echo none -log log.big > /dev/null
echo "LIGGGHTS took $(( $(date +%s) - start )) s"
atoms=$(sed -n 4p big.particles); contacts=$(sed -n 4p big.contacts)
echo "$out/big.particles: $atoms spheres, $(du -m big.particles | cut -f1) MB"
echo "$out/big.contacts: $contacts contacts, $(du -m big.contacts | cut -f1) MB"
