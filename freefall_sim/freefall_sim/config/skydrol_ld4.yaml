# Example parameter file: the nominal rig filled with Skydrol LD-4 (phosphate-ester) instead of MIL-PRF-5606.
# Use: freefall simulate --params freefall_sim/freefall_sim/config/skydrol_ld4.yaml
# A parameter file gives only the keys it changes; units must be the model's (the loader refuses others).
fluid:
  name: Skydrol LD-4
  viscosity_walther_a: {value: 7.5515, unit: "1", source: "[SRC] Walther-law fit for Skydrol LD-4 used by Simscape's stock fluids"}
  viscosity_walther_b: {value: 3.0178, unit: "1", source: "[SRC] as above"}
  viscosity_walther_c: {value: 2.561e-7, unit: m^2/s, source: "[SRC] as above, C = 0.2561 cSt"}
  density_reference: {value: 990.0, unit: kg/m^3, source: "[SRC] Skydrol LD-4 at 24 C"}
  density_reference_temperature: {value: 24.0, unit: degC, source: "[SRC] as above"}
  density_temperature_slope: {value: -0.7813, unit: kg/(m^3 K), source: "[SRC] as above"}
  bulk_modulus: {value: 1.9e9, unit: Pa, source: "[EST] phosphate esters sit between 5606 (1.79 GPa) and Skydrol 500B-4 (2.34 GPa)"}
