# Granulated (crystalline, white) sugar for the bag_storage caking model. SI units.
# Every constant carries its source; "[est]" marks an engineering estimate to override per batch.
name: granulated_sugar

solid:
  # Sucrose crystal density 1587 kg/m^3 (CRC Handbook of Chemistry and Physics, sucrose: 1.587 g/cm^3;
  # the value used here, 1588, is within its rounding).
  density_kg_m3: 1588
  # Crystalline sucrose c_p: NIST Chemistry WebBook gives C_p(solid) ~ 425 J/(mol K) at 298 K, i.e.
  # ~1240 J/(kg K) with M = 0.3423 kg/mol (~1240 [est]).
  specific_heat_j_kgk: 1240

bed:
  # Effective conductivity of the packed bed (air-filled, eps ~ 0.44) by Zehner-Bauer-Schluender,
  # ~0.13 W/(m K) for sugar [est].
  conductivity_w_mk: 0.13

# Particle (Sauter-mean) diameter used by the bridge geometry and the Rumpf equation. Typical
# granulated sugar has a median aperture of 0.4-0.6 mm [est]. The case may override it with
# material.particle_diameter_m or material.size_distribution (the conveyor's outlet PSD).
particle_diameter_m: 5.0e-4

sorption:
  # GAB isotherm X = Xm C K a / ((1 - K a)(1 - K a + C K a)) (van den Berg 1985), with
  # C = c_ref exp(c_enthalpy/R (1/T - 1/T_ref)), K likewise. Crystalline sugar adsorbs very little
  # water below a_w ~ 0.6 and rises steeply towards deliquescence; these constants are [est], chosen
  # to give ~0.02-0.05 % at a_w 0.4-0.6 and 0.068 % (the paper's initial moisture) near a_w 0.77 at
  # 18 C. Replace with a fit to measured isotherms of the batch.
  model: gab
  monolayer_kg_kg: 2.0e-4          # [est]
  c_ref: 5.0                       # [est]
  c_enthalpy_j_mol: 5000           # [est] typical order for the GAB C enthalpy (a few kJ/mol)
  k_ref: 0.95                      # [est] K < 1 keeps the isotherm finite up to a_w = 1
  k_enthalpy_j_mol: 500            # [est] K depends weakly on temperature
  reference_temperature_k: 293.15
  # Linear-driving-force rate of the surface film towards equilibrium, 1/k_m ~ 17 min [est]
  # (the sorption kinetics of sugar films are minutes to hours).
  rate_1_s: 1.0e-3
  # Heat released per kg of vapour taken up: latent heat of vaporisation of water at 20 C,
  # 2.454e6 J/kg (IAPWS steam tables); the excess heat of sorption is neglected [est].
  heat_of_sorption_j_kg: 2.45e6

bridges:
  # Water activity of a saturated sucrose solution, ~0.85 at 25 C (critical relative humidity of
  # crystalline sucrose, Mathlouthi & Roge, Food Chem. 82 (2003) 61). Above it bridge liquid forms.
  deliquescence_activity: 0.85
  # Rate at which excess vapour condenses into bridge liquid, 1/s [est] (near-equilibrium: fast).
  condensation_rate_1_s: 1.0
  # Sucrose solubility ~2.0 kg per kg water at 20 C (~67 wt %; Bubnik et al., Sugar Technologists
  # Manual, 1995). The solute of evaporating film/bridge moisture crystallises into solid bridges.
  solubility_kg_kg_water: 2.0
  # Share of the crystallising solute that ends up at particle contacts [est].
  contact_fraction: 0.2
  # Tensile strength of the recrystallised sucrose bridge material [est] (brittle sugar glass and
  # crystal: of order 1 MPa).
  bridge_tensile_strength_pa: 1.0e6
  # Rumpf (1958): sigma = C_R (1 - eps)/eps F/d^2 with C_R = 9/8 when k eps ~ pi (k coordination number).
  rumpf_coefficient: 1.125
  coordination_voidage_product: 3.1416
# An alias that refers to the list containing it (a cycle).
extra: &loop [*loop]
