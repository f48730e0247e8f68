# cmech built-in material library.
#
# Values are typical handbook or datasheet values at room temperature for the
# stated condition; real batches vary (a few percent for metals, much more for
# polymers and for 3D-printed parts, which depend on print orientation, infill
# and moisture). Use your supplier's datasheet when it matters.
#
# Layout (user libraries use the same):
#   name:                 an identifier, named in a .mech file
#     E:   <number> <pressure unit>     Young's modulus (required)
#     nu:  <number>                     Poisson's ratio (give nu or G, or both)
#     G:   <number> <pressure unit>     shear modulus
#     rho: <number> <density unit>      density (required)
#     source: "..."                     where the values come from (required)
#     note: "..."                       caveats (optional)
# Every dimensional value carries a unit; cmech converts to SI.

# ---------------------------------------------------------------- steels ----

structural_steel:
  E: 200 GPa
  nu: 0.30
  rho: 7850 kg/m^3
  source: "AISC 360 (E = 29000 ksi = 200 GPa), EN 10025 S235/S355 typical; ASM Handbook Vol. 1"
  note: "EN 1993-1-1 uses E = 210 GPa for design; carbon steels lie in 200-210 GPa"

spring_steel:
  E: 206 GPa
  G: 81.5 GPa
  rho: 7850 kg/m^3
  source: "EN 13906-1 design values for EN 10270-1 patented cold-drawn spring wire"
  note: "E and G as given by EN 13906-1 (implied nu = 0.26); for strip, see blue_tempered_steel"

blue_tempered_steel:
  E: 205 GPa
  nu: 0.29
  rho: 7850 kg/m^3
  source: "AISI 1095 hardened and tempered (blue tempered spring strip); MatWeb AISI 1095 typical, ASM Handbook Vol. 1"

stainless_304:
  E: 193 GPa
  nu: 0.29
  rho: 8000 kg/m^3
  source: "AISI 304 annealed; ASM Handbook Vol. 1, AK Steel 304/304L product data typical"
  note: "heavy cold work lowers E by a few percent"

stainless_17_7ph:
  E: 203 GPa
  nu: 0.30
  rho: 7810 kg/m^3
  source: "17-7 PH (condition CH900) spring stainless; AK Steel 17-7 PH product data typical (29.5e6 psi, 0.282 lb/in^3)"

# -------------------------------------------------- aluminium, titanium ----

aluminium_6061_t6:
  E: 68.9 GPa
  nu: 0.33
  rho: 2700 kg/m^3
  source: "ASM Aerospace Specification Metals / MatWeb 6061-T6 typical; ASM Handbook Vol. 2"

aluminium_7075_t6:
  E: 71.7 GPa
  nu: 0.33
  rho: 2810 kg/m^3
  source: "ASM Aerospace Specification Metals / MatWeb 7075-T6 typical; ASM Handbook Vol. 2"

titanium_ti6al4v:
  E: 113.8 GPa
  nu: 0.342
  rho: 4430 kg/m^3
  source: "Ti-6Al-4V (Grade 5) annealed; ASM Aerospace Specification Metals / MatWeb typical"
  note: "additively manufactured Ti-6Al-4V is often 105-120 GPa"

# ----------------------------------------------------- copper alloys -------

brass_c26000:
  E: 110 GPa
  nu: 0.375
  rho: 8530 kg/m^3
  source: "cartridge brass 70/30 (C26000); Copper Development Association data, MatWeb typical"

phosphor_bronze_c51000:
  E: 110 GPa
  G: 41.4 GPa
  rho: 8860 kg/m^3
  source: "phosphor bronze 5 % Sn (C51000); Copper Development Association data (E = 16000 ksi, G = 6000 ksi)"

beryllium_copper_c17200:
  E: 128 GPa
  nu: 0.30
  rho: 8250 kg/m^3
  source: "C17200 age hardened; Materion Alloy 25 datasheet typical (E = 18.5e6 psi, 0.298 lb/in^3)"

copper_c11000:
  E: 115 GPa
  nu: 0.31
  rho: 8890 kg/m^3
  source: "electrolytic tough pitch copper (C11000); Copper Development Association data, MatWeb typical"

# ------------------------------------------------------- shape memory ------

nitinol_austenite:
  E: 75 GPa
  nu: 0.33
  rho: 6450 kg/m^3
  source: "NiTi austenite, typical 70-83 GPa; Johnson Matthey / Memry nitinol technical data"
  note: "superelastic: linear only below about 1 % strain; past that the stress-induced martensite plateau makes the response strongly nonlinear and hysteretic, which cmech does not model. Martensite is 28-41 GPa"

# ----------------------------------------------------- polymers (bulk) -----

pla:
  E: 3.5 GPa
  nu: 0.36
  rho: 1240 kg/m^3
  source: "NatureWorks Ingeo 4043D datasheet (3.6 GPa, 1.24 g/cm^3), typical bulk PLA"
  note: "3D-printed PLA is typically 2.3-3.5 GPa (Ultimaker PLA technical data sheet: 2.35 GPa printed); nu is a typical literature value"

abs:
  E: 2.3 GPa
  nu: 0.35
  rho: 1040 kg/m^3
  source: "MatWeb typical ABS, injection moulded (2.0-2.6 GPa, 1.03-1.06 g/cm^3)"
  note: "3D-printed ABS is typically 1.7-2.2 GPa"

petg:
  E: 2.0 GPa
  nu: 0.38
  rho: 1270 kg/m^3
  source: "Eastman Eastar 6763 copolyester datasheet typical (flexural modulus about 2.0 GPa, 1.27 g/cm^3)"
  note: "nu is a typical value for amorphous polyesters; printed parts are typically 1.6-2.1 GPa"

nylon_pa12:
  E: 1.7 GPa
  nu: 0.40
  rho: 1010 kg/m^3
  source: "PA12 dry; EOS PA 2200 (SLS) datasheet 1.65 GPa, Evonik Vestamid L typical"
  note: "absorbs water: E drops 10-20 % when conditioned; SLS parts are porous (about 930 kg/m^3)"

nylon_pa6:
  E: 3.0 GPa
  nu: 0.39
  rho: 1140 kg/m^3
  source: "PA6 dry as moulded; MatWeb typical (2.6-3.4 GPa, 1.13-1.15 g/cm^3)"
  note: "absorbs water: conditioned at 50 % RH, E falls to about 1.0-1.2 GPa"

tpu_95a:
  E: 26 MPa
  nu: 0.48
  rho: 1220 kg/m^3
  source: "Ultimaker TPU 95A technical data sheet (tensile modulus 26 MPa), typical Shore 95A TPU"
  note: "hyperelastic and nearly incompressible: a small-strain modulus only"

polycarbonate:
  E: 2.4 GPa
  nu: 0.37
  rho: 1200 kg/m^3
  source: "Covestro Makrolon 2407 datasheet typical (2.4 GPa, 1.20 g/cm^3)"

acetal_pom:
  E: 3.0 GPa
  nu: 0.35
  rho: 1420 kg/m^3
  source: "acetal homopolymer; DuPont Delrin 100 datasheet typical (2.9-3.1 GPa; copolymer POM is about 2.8 GPa, 1410 kg/m^3)"

polypropylene:
  E: 1.5 GPa
  nu: 0.42
  rho: 905 kg/m^3
  source: "PP homopolymer; MatWeb typical (1.3-1.8 GPa, 0.90-0.91 g/cm^3)"
  note: "the usual living-hinge material; copolymers are softer (about 1.0 GPa)"

peek:
  E: 3.7 GPa
  nu: 0.40
  rho: 1300 kg/m^3
  source: "unfilled PEEK; Victrex PEEK 450G datasheet typical (3.7 GPa, 1.30 g/cm^3)"

# -------------------------------------------------------- composites -------

carbon_fibre_quasi_isotropic:
  E: 50 GPa
  nu: 0.30
  rho: 1550 kg/m^3
  source: "quasi-isotropic [0/45/-45/90]s carbon/epoxy laminate (T300-class, about 60 % fibre), typical in-plane values"
  note: "the real material is anisotropic; these are in-plane effective values of a quasi-isotropic laminate. A unidirectional strip along the fibres is about 120-140 GPa, and its shear modulus is far lower than the isotropic formula gives"
