# Example parameter file: the nominal rig filled with MIL-PRF-5606 (mineral oil, the fluid of smaller aircraft and
# of military ones) instead of Skydrol LD-4. The sizing and calibration stay the nominal's; the extension takes
# ~6 % less time with the thinner, lighter fluid (docs/model.md).
# Use: freefall simulate --params freefall_sim/freefall_sim/config/mil_prf_5606.yaml
# A parameter file gives only the keys it changes; units must be the model's (the loader refuses others).
fluid:
  name: MIL-PRF-5606
  viscosity_walther_a: {value: 7.450, unit: "1", source: "[SRC] Walther-law fit for MIL-F-5606 used by Simscape's stock fluids (log log (nu_cSt + C) = A - B log T_K)"}
  viscosity_walther_b: {value: 2.970, unit: "1", source: "[SRC] as above"}
  viscosity_walther_c: {value: 1.6e-7, unit: m^2/s, source: "[SRC] as above, C = 0.16 cSt"}
  density_reference: {value: 860.0, unit: kg/m^3, source: "[SRC] MIL-F-5606 at 20 C (Simscape stock fluid)"}
  density_reference_temperature: {value: 20.0, unit: degC, source: "[SRC] as above"}
  density_temperature_slope: {value: -0.63, unit: kg/(m^3 K), source: "[SRC] as above"}
  bulk_modulus: {value: 1.79e9, unit: Pa, source: "[SRC] MIL-PRF-5606 isentropic tangent bulk modulus ~1.79 GPa"}
