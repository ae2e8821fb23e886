# A small furnished office building for the end-to-end tests: 4 offices off one corridor,
# made by `cargo run --release -p roomtour-behaviors --example make_office_building -- DIR
# --corridors 1 --offices-per-side 2 --seed 3`.
image: small-office.png
resolution: 0.05
origin: [0, 0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
