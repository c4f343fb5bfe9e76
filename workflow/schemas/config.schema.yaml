$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  longrunout workflow configuration. Units are SI unless a key name says
  otherwise (_d = in mean grain diameters, _s = seconds, theta in degrees).
type: object
additionalProperties: false
anyOf: [{required: [scenes]}, {required: [collapse]}, {required: [shear]}, {required: [threshold]}, {required: [slide]}]  # incline scenes, column collapses, plane shear, or any mix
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
  collapse:
    description: >
      Column-collapse scenes (analysis.scenes.CollapseCase, docs/spreading.md): a column of
      width L_i_d and nominal aspect ratio a = H_i/L_i released on the glued base, run until at rest.
    type: object
    minProperties: 1
    additionalProperties: {$ref: "#/$defs/collapse_scene"}
  shear:
    description: >
      Plane-shear scenes (analysis.scenes.ShearCase, docs/plane_shear.md): a Lees-Edwards cell of
      the incline's grains sheared at imposed normal stress P, one run per target inertial number I and seed.
    type: object
    minProperties: 1
    additionalProperties: {$ref: "#/$defs/shear_scene"}
  threshold:
    description: >
      Flow-threshold scenes (analysis.scenes.ThresholdCase, docs/threshold.md): periodic incline layers
      tilted from rest (protocol start, h_start) or brought from a steeper flow (protocol stop, h_stop).
    type: object
    minProperties: 1
    additionalProperties: {$ref: "#/$defs/threshold_scene"}
  slide:
    description: >
      Finite-slide scenes (analysis.scenes.SlideCase, docs/slide.md): a layer covering a glued slope of
      height H_d and angle theta released into a flat valley, run until at rest.
    type: object
    minProperties: 1
    additionalProperties: {$ref: "#/$defs/slide_scene"}
  ranks:
    description: MPI ranks per LAMMPS run (resources.tasks).
    type: integer
    minimum: 1
    default: 1
  allow_unstable:
    description: Run settings outside the measured stable region (with a loud warning).
    type: boolean
    default: false
  calibration:
    description: >
      Which calibration of mu(I) the theory of the figures and claims uses
      (analysis.science.calibration.sources, docs/calibration.md): source shear = plane shear at
      imposed pressure (the tracked file shear_rheology), incline = the steady incline flows of this
      config (rule calibrate, kept as the cross-check); form linear (Eq. 5), saturating (its tangent at
      tangent_I) or chosen (the form the plane-shear fits chose by AIC).
    type: object
    additionalProperties: false
    default: {}
    properties:
      source: {type: string, enum: [shear, incline], default: shear}
      form: {type: string, enum: [chosen, linear, saturating], default: chosen}
      shear_rheology: {type: string, minLength: 1, default: docs/plane_shear/rheology.json,
                       description: "plane-shear rheology.json, relative to the project root"}
      tangent_I: {type: [number, "null"], exclusiveMinimum: 0, default: null,
                  description: "inertial number where the saturating law is linearised (null: see tangent_theta)"}
      tangent_theta: {type: [number, "null"], exclusiveMinimum: 0, exclusiveMaximum: 90, default: null,
                      description: "slope angle [deg] whose steady I is the tangent point (null: the Figure 3 angle
                        when the acceleration scene has one, else the shear file's I_ref)"}
  allow_expensive:
    description: >
      Run cases that the cost model (analysis.dem.cost) predicts to take more than
      30 CPU-days each (analysis.dem.budget.MAX_CPU_DAYS); refused otherwise.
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
                         description: "depth profiles: interval between snapshots, or between the samples of a window average [s]; null = no profiles"}
      profiles_average:
        type: string
        enum: [snapshot, window]
        default: snapshot
        description: >
          snapshot = instantaneous profiles every profiles_every_s (comparable with the dumps);
          window = (slope_stop steady only) profiles averaged over each block of the steady window,
          sampled every profiles_every_s; profiles.h5 keeps the blocks of the final window
      profile_bin_d: {type: number, exclusiveMinimum: 0, default: 1.0,
                      description: "profile bin height [d]; at most the thinnest h_d of the scene (with profiles or dumps)"}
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
      fidelity_by_h:
        description: >
          a fidelity per settled thickness, e.g. {24: fine}: cases whose h_d equals a key (a
          thickness [d] of the scene's h_d; 24, 24.0 and "24" are the same key) use that fidelity
          (a name under fidelities) instead of fidelity, with their own packing under
          results/packings/<that fidelity>/; the other thicknesses keep fidelity. Case names and
          folders do not change. The keys are stored as canonical strings ("24", "22.5";
          analysis.scenes.normalise_keys).
        type: object
        default: {}
        additionalProperties: {type: string}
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
      steady_tol: {type: number, exclusiveMinimum: 0, default: 0.02,
                   description: "steady: largest relative drift of v_COM over the window, |slope| W / mean v_COM"}
      steady_window_s: {type: number, exclusiveMinimum: 0, default: 2.0,
                        description: "steady: shortest window W [s]; W = max(steady_window_s, steady_min_T * T) (lammps_inputs/README.md)"}
      steady_min_T:
        type: number
        exclusiveMinimum: 0
        default: 5.0
        description: >
          steady: the window W is at least steady_min_T acceleration times T of the model
          (Eq. 9, theory.acceleration_time of h_d*d, theta and steady_rheology), so it grows as h^(3/2)
      steady_blocks: {type: integer, minimum: 8, default: 10,
                      description: "steady: the window is cut into this many blocks; their means are regressed on time"}
      steady_k: {type: number, exclusiveMinimum: 0, default: 2.0,
                 description: "steady: the slope of v_COM(t) must be below steady_k standard errors"}
      steady_rheology:
        description: "steady: the mu(I) rheology that sets T (the project's DEM calibration at fidelity fast)"
        type: object
        additionalProperties: false
        default: {}
        properties:
          mu0: {type: number, exclusiveMinimum: 0, default: 0.26}
          beta: {type: number, exclusiveMinimum: 0, default: 1.0}
          nu: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.79}
      flat_max_s: {type: number, exclusiveMinimum: 0, default: 30.0, description: "upper bound of the flat stage [s]"}
      v_stop: {type: number, exclusiveMinimum: 0, default: 0.005, description: "flat stage ends when |v_COM| < v_stop [m/s]"}
      checkpoint_every_s:
        type: [number, "null"]
        minimum: 0
        default: null
        description: >
          simulated time between checkpoints of the LAMMPS run [s] (restart + state, so that an
          interrupted run resumes; steady runs checkpoint at whole detector blocks); null = automatic
          (runs predicted above 10 CPU-minutes, every ~2 predicted CPU-minutes; analysis.dem.decks);
          0 = never
      h_d: {$ref: "#/$defs/list_of_positive", description: "settled thickness [d]"}
      theta: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 60}, description: "slope angle [deg]"}
      H_com: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}, description: "COM drop height [m]"}
      width_d: {$ref: "#/$defs/list_of_positive", default: [96], description: "periodic width [d], at least 8 (analysis.scenes.MIN_WIDTH_D)"}
      d: {$ref: "#/$defs/list_of_positive", description: "mean grain diameter [m], swept like theta; default: material.d"}
      g: {$ref: "#/$defs/list_of_positive", description: "gravity [m/s^2], swept like theta; default: material.g"}
      seed: {type: array, minItems: 1, items: {type: integer, minimum: 1}, default: [1]}
      exclude:
        description: >
          names of cases of the sweep not to run (e.g. h96_s2: one seed of one thickness that a
          budget cannot afford); each must be a case of the scene. Ensembles then hold fewer seeds.
        type: array
        items: {type: string}
        default: []
      outputs: {$ref: "#/$defs/outputs", default: {}}
  list_of_positive:
    type: array
    minItems: 1
    items: {type: number, exclusiveMinimum: 0}
  collapse_scene:
    type: object
    additionalProperties: false
    required: [L_i_d, aspect]
    properties:
      description: {type: string}
      fidelity: {type: string, default: default}
      L_i_d:
        description: "column widths [d]"
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
      aspect:
        description: "nominal aspect ratios a = H_i / L_i (the settled column is measured)"
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0, maximum: 64}
      seed: {type: array, minItems: 1, items: {type: integer, minimum: 0}, default: [1]}
      base_length_d: {type: [number, "null"], exclusiveMinimum: 0, default: null,
                      description: "glued base length from the back wall [d]; null = L_i (1 + 8 a^(2/3)) + 20 d"}
      collapse_max_s: {type: number, exclusiveMinimum: 0, default: 30.0,
                       description: "upper bound of the collapse [s]; not at rest by then = the rule fails"}
      rest_min_tau: {type: number, minimum: 0, default: 3.0,
                     description: "rest is tested only after rest_min_tau * sqrt(H_i/g) [s]"}
      ke_rest_gd: {type: number, exclusiveMinimum: 0, default: 1.0e-6,
                   description: "at rest: kinetic energy per unit mass below ke_rest_gd * g * d (as settling)"}
      outputs:
        type: object
        additionalProperties: false
        default: {}
        properties:
          series_every_s: {type: number, exclusiveMinimum: 0, default: 0.02,
                           description: "COM and toe series interval [s]"}
          dumps_every_s: {type: [number, "null"], exclusiveMinimum: 0, default: null,
                          description: "per-atom dump interval during the collapse [s]; null = none"}
          overlap_checks: {type: integer, minimum: 1, default: 10,
                           description: "overlap snapshots over the first 6 sqrt(H_i/g) of the collapse (then at the same interval)"}
  shear_scene:
    type: object
    additionalProperties: false
    required: [I]
    properties:
      description: {type: string}
      fidelity: {type: string, default: default}
      I:
        description: "target inertial numbers I = gdot d / sqrt(P / rho_p); the shear rate gdot follows"
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0, maximum: 2}
      seed: {type: array, minItems: 1, items: {type: integer, minimum: 1}, default: [1, 2, 3]}
      pressure: {type: number, exclusiveMinimum: 0, default: 2.0e+4,
                 description: "imposed normal stress p_yy [Pa] (2e4 Pa: the mid-depth of a 24 d incline layer)"}
      grains: {type: integer, minimum: 64, maximum: 20000, default: 400,
               description: "grains in the cell (a square lattice of round(sqrt(grains))^2 grains)"}
      block_strain: {type: number, exclusiveMinimum: 0, default: 1.0,
                     description: "shear strain of one block of the steady test"}
      steady_blocks: {type: integer, minimum: 8, default: 8,
                      description: "blocks in the window of the steady test (mu and phi block means regressed on time)"}
      steady_k: {type: number, exclusiveMinimum: 0, default: 2.0,
                 description: "steady when the slope of mu and of phi is below steady_k standard errors"}
      steady_tol: {type: number, exclusiveMinimum: 0, default: 0.05,
                   description: "and the drift of mu and of phi over the window, |slope| W / mean, below steady_tol"}
      min_strain: {type: number, minimum: 0, default: 2.0,
                   description: "strain before the first window may start (the compaction transient)"}
      max_strain: {type: number, exclusiveMinimum: 0, default: 40.0,
                   description: "not steady by this strain: LONGRUNOUT ERROR and the rule fails"}
      servo_gain: {type: number, exclusiveMinimum: 0, default: 1.0,
                   description: "height servo dL_y/dt = servo_gain L_y (p_yy - P)/P [1/s] (fix deform/pressure)"}
      servo_max_rate: {type: number, exclusiveMinimum: 0, default: 0.5,
                       description: "largest |dL_y/dt|/L_y of the servo [1/s]"}
      profile_bins: {type: integer, minimum: 4, default: 10,
                     description: "bins of the velocity profile across the cell"}
  threshold_scene:
    type: object
    additionalProperties: false
    required: [protocol, grid]
    properties:
      description: {type: string}
      fidelity: {type: string, default: default}
      protocol:
        type: string
        enum: [start, stop]
        description: "start: a layer at rest tilted to theta (h_start); stop: a layer flowing at theta_prep set to theta (h_stop)"
      grid:
        description: "the angles and, for each, its thicknesses"
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [theta, h_d]
          properties:
            theta: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 60, description: "angle of the test [deg]"}
            h_d: {type: array, minItems: 1, items: {type: number, minimum: 2, maximum: 200},
                  description: "nominal thicknesses [d]"}
      seed: {type: array, minItems: 1, items: {type: integer, minimum: 0}, default: [1, 2, 3, 4, 5]}
      width_d: {type: number, exclusiveMinimum: 0, default: 48, description: "periodic width [d]"}
      theta_prep: {type: [number, "null"], exclusiveMinimum: 0, exclusiveMaximum: 60, default: null,
                   description: "stop only: angle of the preparation flow [deg], steeper than every theta"}
      prep_tau: {type: number, exclusiveMinimum: 0, default: 30.0,
                 description: "stop only: duration of the preparation flow [sqrt(h/g)]"}
      t_max_tau: {type: number, exclusiveMinimum: 0, default: 200.0,
                  description: "upper bound of the test at theta [sqrt(h/g)]; the outcome is decided by then"}
      v_flow_gd: {type: number, exclusiveMinimum: 0, default: 0.1,
                  description: "flowing: v_COM above v_flow_gd sqrt(g d)"}
      v_stop_gd: {type: number, exclusiveMinimum: 0, default: 0.005,
                  description: "stopped: root mean square of v_COM over the window below v_stop_gd sqrt(g d) (0.005 m/s at d = 0.1 m: the incline's v_stop)"}
      window_tau: {type: number, exclusiveMinimum: 0, default: 5.0,
                   description: "stop only: the window of the at-rest test [sqrt(h/g)]"}
      onset_min_tau: {type: number, minimum: 0, default: 10.0,
                      description: "start only: v_COM above v_flow counts as a flow only after this time [sqrt(h/g)] (the slip at the sudden tilt is a transient)"}
      outputs:
        type: object
        additionalProperties: false
        default: {}
        properties:
          series_every_s: {type: number, exclusiveMinimum: 0, default: 0.05, description: "v_COM series interval [s]"}
          overlap_checks: {type: integer, minimum: 1, default: 10, description: "overlap snapshots over the run"}
  slide_scene:
    type: object
    additionalProperties: false
    required: [H_d, theta]
    properties:
      description: {type: string}
      fidelity: {type: string, default: default}
      H_d:
        description: "slope heights H [d] (top of the slope above the valley floor)"
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0, maximum: 2000}
      theta:
        description: "slope angles [deg]"
        type: array
        minItems: 1
        items: {type: number}
      seed: {type: array, minItems: 1, items: {type: integer, minimum: 0}, default: [1]}
      thickness_ratio: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.2,
                        description: "layer thickness normal to the slope / H (fixed geometry: H / A^(1/2) fixed)"}
      valley_length_d: {type: [number, "null"], exclusiveMinimum: 0, default: null,
                        description: "glued valley floor from the foot of the slope to the end wall [d]; null = 3 H + (A / tan 5 deg)^(1/2) + 30 d"}
      slide_max_s: {type: number, exclusiveMinimum: 0, default: 60.0,
                    description: "upper bound of the slide [s]; not at rest by then = the rule fails"}
      rest_min_tau: {type: number, minimum: 0, default: 3.0,
                     description: "rest is tested only after rest_min_tau * sqrt(H/g) [s]"}
      ke_rest_gd: {type: number, exclusiveMinimum: 0, default: 1.0e-6,
                   description: "at rest: kinetic energy per unit mass below ke_rest_gd * g * d"}
      outputs:
        type: object
        additionalProperties: false
        default: {}
        properties:
          series_every_s: {type: number, exclusiveMinimum: 0, default: 0.02,
                           description: "COM and toe series interval [s]"}
          dumps_every_s: {type: [number, "null"], exclusiveMinimum: 0, default: null,
                          description: "per-atom dump interval during the slide [s]; null = none"}
          overlap_checks: {type: integer, minimum: 1, default: 10,
                           description: "overlap snapshots over the first 8 sqrt(H/g) of the slide (then at the same interval)"}
