#!/usr/bin/env bash
# The README's first command: build the FMU and ride it.
#   bash scripts/demo.sh
# 1. builds target/fmu/RailVehicle.fmu (release cdylib + modelDescription.xml + docs);
# 2. rides the FMU, with its internal irregularity generator, for 60 s at 200 km/h over the
#    ORE B176 "low irregularity" vertical spectrum: RMS and Sperling Wz of the carbody
#    accelerations, time series in out/ride.csv and a plot in out/ride.svg;
# 3. prints the frequency-domain answer for the same ride for comparison;
# 4. couples the vehicle FMU (external track) with the bridge FMU for a passage over a 25-m
#    span at 200 km/h (`railvib cosim`), against the monolithic reference: out/passage.csv,
#    out/passage.svg.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p out
cargo run --release -q -p fmu-build
cargo build --release -q --bin railvib
./target/release/railvib simulate --fmu target/fmu/RailVehicle.fmu \
  --set irregularity_source=1 --set speed=55.5556 --set spectrum=ore-b176-low --set seed=1 \
  --stop-time 60 --step 0.001 --outputs acc_centre,acc_bogie1,acc_bogie2,z_c \
  --output out/ride.csv --plot out/ride.svg --summary
echo
./target/release/railvib ride --speed-kmh 200 --spectrum ore-b176-low
echo
./target/release/railvib cosim --reference --csv out/passage.csv --plot out/passage.svg
