$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  longrunout workflow configuration. Units are SI unless a key name says
  otherwise (_d = in mean grain diameters, _s = seconds, theta in degrees).
type: object
additionalProperties: false
required: [scenes]
properties:
  material:
    description: Grain material and contact law (paper, section 2.1 and Eq. 2).
    type: object
    additionalProperties: false
    default: {}
    properties:
      d: {type: number, exclusiveMinimum: 0, default: 0.1, description: "mean grain diameter [m]"}
      poisson: {type: number, minimum: 0, exclusiveMaximum: 0.5, default: 0.235}
      rho_p: {type: number, exclusiveMinimum: 0, default: 2500.0, description: "grain density [kg/m^3]"}
      mu_gg: {type: number, minimum: 0, maximum: 10, default: 0.5, description: "grain-grain Coulomb friction"}
      damping:
        type: string
        enum: [viscoelastic, coeff_restitution]
        default: viscoelastic
        description: "viscoelastic = paper's gamma in units of d*sqrt(rho_p*E); coeff_restitution = constant e"
      gamma: {type: number, minimum: 0, default: 0.8, description: "paper's normal damping coefficient (reduced units)"}
      restitution: {type: [number, "null"], exclusiveMinimum: 0, maximum: 1, default: null}
      tangential_stiffness: {type: string, enum: [paper, mindlin], default: paper}
      g: {type: number, exclusiveMinimum: 0, default: 9.81, description: "gravity [m/s^2]"}
  fidelities:
    description: Named numerical settings; each scene picks one.
    type: object
    default: {}
    additionalProperties: {$ref: "#/$defs/fidelity"}
  scenes:
    type: object
    minProperties: 1
    additionalProperties: {$ref: "#/$defs/scene"}
  ranks:
    description: MPI ranks per LAMMPS run (resources.tasks).
    type: integer
    minimum: 1
    default: 1
  allow_unstable:
    description: Run settings outside the measured stable region (with a loud warning).
    type: boolean
    default: false

$defs:
  fidelity:
    type: object
    additionalProperties: false
    properties:
      E: {type: number, exclusiveMinimum: 0, default: 1.31e+10, description: "Young's modulus [Pa]"}
      dt_factor: {type: number, exclusiveMinimum: 0, default: 1.0, description: "time step in units of 0.1*d*sqrt(rho_p/E)"}
      skin_d: {type: number, exclusiveMinimum: 0, default: 0.3, description: "neighbour skin [d]"}
      max_overlap_d: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.05,
                      description: "largest grain overlap allowed [d]; above it the run fails"}
      pair_style:
        type: string
        enum: [granular, gran/hertz/history]
        default: granular
        description: "same contact law either way (docs/contact_model.md); the classic style is ~1.7x faster"
  outputs:
    type: object
    additionalProperties: false
    default: {}
    properties:
      com_every_s: {type: number, exclusiveMinimum: 0, default: 0.05, description: "COM series interval [s]"}
      profiles_every_s: {type: [number, "null"], exclusiveMinimum: 0, default: null,
                         description: "depth profiles interval [s]; null = no profiles"}
      profile_bin_d: {type: number, exclusiveMinimum: 0, default: 1.0, description: "profile bin height [d]"}
      dumps_every_s: {type: [number, "null"], exclusiveMinimum: 0, default: null,
                      description: "per-atom dump interval [s]; null = no dumps"}
      overlap_checks: {type: integer, minimum: 1, default: 10,
                       description: "snapshots over the run used to check grain overlaps"}
  scene:
    type: object
    additionalProperties: false
    required: [h_d, theta]
    properties:
      description: {type: string}
      fidelity: {type: string, default: default}
      stages:
        type: string
        enum: [slope, slope+flat]
        default: slope
      slope_stop:
        description: >
          distance = leave the slope when the COM has travelled H_com/sin(theta) (needs H_com);
          duration = fixed time on the slope; steady = stop when v_COM is steady within steady_tol.
        type: string
        enum: [distance, duration, steady]
        default: duration
      duration_s: {type: number, exclusiveMinimum: 0, default: 20.0, description: "slope time (duration) or upper bound (steady, distance) [s]"}
      steady_tol: {type: number, exclusiveMinimum: 0, default: 0.01, description: "relative change of v_COM between two windows"}
      steady_window_s: {type: number, exclusiveMinimum: 0, default: 2.0}
      flat_max_s: {type: number, exclusiveMinimum: 0, default: 30.0, description: "upper bound of the flat stage [s]"}
      v_stop: {type: number, exclusiveMinimum: 0, default: 0.005, description: "flat stage ends when |v_COM| < v_stop [m/s]"}
      h_d: {$ref: "#/$defs/list_of_positive", description: "settled thickness [d]"}
      theta: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 60}, description: "slope angle [deg]"}
      H_com: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}, description: "COM drop height [m]"}
      width_d: {$ref: "#/$defs/list_of_positive", default: [96]}
      seed: {type: array, minItems: 1, items: {type: integer, minimum: 1}, default: [1]}
      outputs: {$ref: "#/$defs/outputs", default: {}}
  list_of_positive:
    type: array
    minItems: 1
    items: {type: number, exclusiveMinimum: 0}
