//! The tracking law (MODEL.md §6): `Tracking`, its `TrackingCommand` and
//! `TrackingGains`, and the conversion of `safb.reference` objects to the
//! core's `ReferenceSpec`.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use safb_core::nalgebra::{Quaternion, Vector3};
use safb_core::{
    AnyReference, AttitudeKinematics, Controller, Params, ReferencePoint, ReferenceSpec, Saturation, State, Tracking,
    TrackingCommand, TrackingGains,
};

use crate::controller::true_estimates;
use crate::convert::{
    array1, check_finite, finite_scalar, finite_state, finite_vector, input, overlay, section_dict, to_json, FloatArg,
};
use crate::errors::{type_error, value_error, CoreResultExt};
use crate::plant::PyActuation;
use crate::types::{py_float, PyParams};

// --------------------------------------------------------------------------------------------
// TrackingGains

/// The tracking law's gains (MODEL.md §6.4 by default): keyword arguments
/// named like the fields of the core's `TrackingGains` and the scenario
/// file's `[controller.tracking]` section (`roll={"c1": 12.0, ...}`,
/// `tilt_max=0.5`, …), every one optional; a channel's dict may be
/// partial. Read a field as an attribute (`gains.roll["c1"]`,
/// `gains.tilt_max`) or all with `to_dict()`. Frozen, compared by value,
/// picklable.
///
/// Parameters
/// ----------
/// **fields
///     roll, pitch, yaw, altitude, horizontal (dicts of c1, c2, k_i, k_s,
///     epsilon); adaptation_rate (10), disturbance_gamma (3),
///     design_noise (4); leakage, dead_zone_factor, parameter_uncertainty,
///     gravity_uncertainty, disturbance_fraction, tilt_max,
///     thrust_to_weight, thrust_cap, thrust_floor, feedback_cutoff,
///     command_filter_omega, command_filter_zeta.
///
/// Raises
/// ------
/// TypeError
///     An unknown field or a value of the wrong type.
/// SafbError
///     A gain outside its domain.
#[pyclass(name = "TrackingGains", module = "safb", frozen, eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct PyTrackingGains {
    /// Validated.
    pub inner: TrackingGains<f64>,
}

impl PyTrackingGains {
    /// From a `TrackingGains` or a dict of its fields.
    pub fn from_any(obj: &Bound<'_, PyAny>) -> PyResult<TrackingGains<f64>> {
        if let Ok(g) = obj.cast::<PyTrackingGains>() {
            return Ok(g.get().inner);
        }
        if obj.is_instance_of::<PyDict>() {
            return Self::over(&TrackingGains::default(), obj);
        }
        Err(type_error("tracking_gains must be a TrackingGains or a dict of its fields"))
    }

    /// `fields` (a dict) laid over `base`, validated.
    fn over(base: &TrackingGains<f64>, fields: &Bound<'_, PyAny>) -> PyResult<TrackingGains<f64>> {
        let mut value = serde_json::to_value(base).map_err(|e| value_error(e.to_string()))?;
        overlay(&mut value, to_json(fields, "")?, "")?;
        let gains: TrackingGains<f64> =
            serde_json::from_value(value).map_err(|e| type_error(format!("TrackingGains: {e}")))?;
        gains.validate().map_err(|e| crate::errors::safb_error(format!("tracking_gains: {e}")))?;
        Ok(gains)
    }

    fn dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        Ok(section_dict(py, &self.inner)?.cast_into::<PyDict>()?)
    }
}

#[pymethods]
impl PyTrackingGains {
    #[new]
    #[pyo3(signature = (**fields))]
    fn new(fields: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let base = TrackingGains::default();
        Ok(Self {
            inner: match fields {
                Some(f) => Self::over(&base, f.as_any())?,
                None => base,
            },
        })
    }

    /// Every field, as a dict of floats, lists and dicts (the file's layout).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.dict(py)
    }

    /// A copy with the given fields replaced.
    ///
    /// Parameters
    /// ----------
    /// **changes
    ///     The constructor's keywords; a channel's dict may be partial.
    ///
    /// Returns
    /// -------
    /// TrackingGains
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(Self {
            inner: match changes {
                Some(c) => Self::over(&self.inner, c.as_any())?,
                None => self.inner,
            },
        })
    }

    /// Roll: c1 10, c2 12, kI 20, ks 1, ε 0.2 (a dict of c1, c2, k_i, k_s, epsilon).
    #[getter]
    fn roll<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.roll)
    }
    /// Pitch: as roll.
    #[getter]
    fn pitch<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.pitch)
    }
    /// Yaw: c1 4, c2 5, kI 4, ks 0.5, ε 0.2.
    #[getter]
    fn yaw<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.yaw)
    }
    /// Altitude: c1 2, c2 2, kI 1, ks 0.2, ε 0.1.
    #[getter]
    fn altitude<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.altitude)
    }
    /// x and y, the outer loop (ks unused): c1 1.5, c2 1, kI 0.8.
    #[getter]
    fn horizontal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        section_dict(py, &self.inner.horizontal)
    }
    /// r in γk = r·nk² for φ̂1…φ̂10 (10).
    #[getter]
    fn adaptation_rate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.adaptation_rate)
    }
    /// γ of d̂φ, d̂θ, d̂ψ (3).
    #[getter]
    fn disturbance_gamma<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.disturbance_gamma)
    }
    /// The design noise σ of angle [rad], rate [rad/s], position [m], velocity [m/s] (4).
    #[getter]
    fn design_noise<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.design_noise)
    }
    /// σ [1/s], the leakage toward the nominal values.
    #[getter]
    fn leakage(&self) -> f64 {
        self.inner.leakage
    }
    /// e2₀ = factor·√(σ_q̇² + (c1 σ_q)²).
    #[getter]
    fn dead_zone_factor(&self) -> f64 {
        self.inner.dead_zone_factor
    }
    /// Relative uncertainty of m, Ix, Iy, Iz, Jr behind the bounds.
    #[getter]
    fn parameter_uncertainty(&self) -> f64 {
        self.inner.parameter_uncertainty
    }
    /// Relative uncertainty of g (bounds of φ̂9).
    #[getter]
    fn gravity_uncertainty(&self) -> f64 {
        self.inner.gravity_uncertainty
    }
    /// |d̂| ≤ this × the channel's authority at hover.
    #[getter]
    fn disturbance_fraction(&self) -> f64 {
        self.inner.disturbance_fraction
    }
    /// The tilt cone's half-angle [rad].
    #[getter]
    fn tilt_max(&self) -> f64 {
        self.inner.tilt_max
    }
    /// The thrust-to-weight ratio the law designs for (> 1).
    #[getter]
    fn thrust_to_weight(&self) -> f64 {
        self.inner.thrust_to_weight
    }
    /// U1 ≤ this × the maximum thrust.
    #[getter]
    fn thrust_cap(&self) -> f64 {
        self.inner.thrust_cap
    }
    /// F_z ≥ this × m g.
    #[getter]
    fn thrust_floor(&self) -> f64 {
        self.inner.thrust_floor
    }
    /// The outer loop's feedback low-pass cut-off [Hz] (0: none).
    #[getter]
    fn feedback_cutoff(&self) -> f64 {
        self.inner.feedback_cutoff
    }
    /// The command filters' ωn [rad/s].
    #[getter]
    fn command_filter_omega(&self) -> f64 {
        self.inner.command_filter_omega
    }
    /// The command filters' damping ζ.
    #[getter]
    fn command_filter_zeta(&self) -> f64 {
        self.inner.command_filter_zeta
    }

    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        Ok((PyTuple::empty(py), self.dict(py)?))
    }

    /// `TrackingGains(...)` with the fields that differ from the default.
    pub fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let d = PyTrackingGains { inner: TrackingGains::default() }.dict(py)?;
        let mut parts = Vec::new();
        for (k, v) in self.dict(py)?.iter() {
            if !d.get_item(&k)?.is_some_and(|dv| dv.eq(&v).unwrap_or(false)) {
                parts.push(format!("{}={}", k.str()?, v.repr()?));
            }
        }
        Ok(format!("TrackingGains({})", parts.join(", ")))
    }
}

// --------------------------------------------------------------------------------------------
// References

/// A reference (`safb.reference` object with `to_dict()`, or a dict in the
/// file's `[reference]` layout with `kind`) as the core's `ReferenceSpec`:
/// the kind's defaults, the given fields laid over (unknown ones refused).
pub fn reference_spec(obj: &Bound<'_, PyAny>) -> PyResult<ReferenceSpec<f64>> {
    let dict = if obj.is_instance_of::<PyDict>() {
        obj.clone()
    } else if obj.hasattr("to_dict")? {
        obj.call_method0("to_dict")?
    } else {
        return Err(type_error(
            "reference must be a safb.reference object (Setpoint, Waypoints, Circle, Figure8, Lissajous, Samples) \
             or a dict with a 'kind'",
        ));
    };
    let mut user = to_json(&dict, "reference")?;
    let kind = match user.get("kind") {
        None => "setpoint".to_string(),
        Some(serde_json::Value::String(k)) => k.clone(),
        Some(other) => return Err(type_error(format!("reference.kind must be a str, not {other}"))),
    };
    let default = ReferenceSpec::<f64>::default_of(&kind).ok_or_else(|| {
        value_error(format!("reference.kind is {kind:?}: it must be one of {}", ReferenceSpec::<f64>::KINDS.join(", ")))
    })?;
    if let Some(map) = user.as_object_mut() {
        map.insert("kind".into(), serde_json::Value::String(kind));
    }
    let mut base = serde_json::to_value(default).map_err(|e| value_error(e.to_string()))?;
    overlay(&mut base, user, "reference")?;
    serde_json::from_value(base).map_err(|e| type_error(format!("in `reference`: {e}")))
}

/// A `ReferenceSpec` as a `safb.reference` object.
pub fn reference_object<'py>(py: Python<'py>, spec: &ReferenceSpec<f64>) -> PyResult<Bound<'py, PyAny>> {
    let d = section_dict(py, spec)?;
    py.import("safb.reference")?.call_method1("from_dict", (d,))
}

/// A reference as the core reads it: validated as the core would build it
/// for a vehicle starting at `initial_position`, every default filled in.
///
/// Parameters
/// ----------
/// reference : safb.reference object or dict
///     A `safb.reference` object, or a dict in the scenario file's
///     `reference` layout with its `kind`.
/// initial_position : array_like of shape (3,), optional
///     Where the vehicle starts, metres (default the origin).
///
/// Returns
/// -------
/// dict
///     The complete `reference` section.
///
/// Raises
/// ------
/// SafbError
///     A reference the core refuses (the message names the field).
/// TypeError, ValueError
///     An unknown kind or field, or a value of the wrong type.
#[pyfunction]
#[pyo3(signature = (reference, *, initial_position = None))]
pub fn resolve_reference<'py>(
    py: Python<'py>,
    reference: &Bound<'py, PyAny>,
    initial_position: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = match initial_position {
        Some(p) => finite_vector::<3>(p, "initial_position")?,
        None => [0.0; 3],
    };
    let spec = reference_spec(reference)?;
    spec.build(&p.into()).py()?;
    section_dict(py, &spec)
}

// --------------------------------------------------------------------------------------------
// Tracking

/// The tracking law of MODEL.md §6 on a reference: position and
/// trajectory tracking with integral action, a boundary-layer sliding term
/// and robust, projected adaptation of 13 estimates φ̂1…φ̂10, d̂φ, d̂θ, d̂ψ.
///
/// Copies keep everything; pickling is refused (the law's filters and
/// integral states are not restorable from its arguments).
///
/// Parameters
/// ----------
/// params : Params, optional
///     The nominal parameters the law believes (default: the paper's
///     Table 1); the estimates start at their true values, d̂ at 0.
/// gains : TrackingGains or dict, optional
///     The gains (default MODEL.md §6.4's).
/// reference : safb.reference object or dict, optional
///     What to follow (default: hold `initial_position`).
/// dt : float, default 1e-3
///     The control period, seconds.
/// initial_position : array_like of shape (3,), optional
///     Where the vehicle starts, metres (default the origin).
/// kinematics : {"small_rate", "body_rates"}, default "small_rate"
///     The attitude channels on Euler-angle rates as the paper's plant
///     (MODEL.md §6.1) or on body rates (§9.3, a rigid body whose gyro
///     measures ω; see `state_from_body`).
///
/// Raises
/// ------
/// SafbError
///     Parameters, gains, a reference or dt the core refuses.
/// TypeError
///     A value of the wrong type.
/// ValueError
///     An unknown kinematics.
#[pyclass(name = "Tracking", module = "safb")]
pub struct PyTracking {
    inner: Tracking<f64, AnyReference<f64>>,
    spec: ReferenceSpec<f64>,
}

/// The 13 true estimates from a `Params`/`Quadrotor` (d = 0) or a 13-vector.
fn truth_arg(obj: &Bound<'_, PyAny>) -> PyResult<[f64; 13]> {
    let v = match true_estimates(obj)? {
        Some(phi) => {
            let mut v = [0.0; 13];
            v.iter_mut().zip(phi.values).for_each(|(d, s)| *d = s);
            v
        }
        None => finite_vector::<13>(obj, "truth")?,
    };
    check_finite(&v, "truth")?;
    Ok(v)
}

/// Which channels saturated: None (none), a bool (all or none), an
/// `Actuation` (what its clip touched) or a dict of `thrust`, `roll`,
/// `pitch`, `yaw` bools.
pub fn saturation_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Saturation> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(Saturation::NONE) };
    if let Ok(a) = obj.cast::<PyActuation>() {
        return Ok(a.get().saturation);
    }
    if let Ok(all) = obj.cast::<pyo3::types::PyBool>() {
        let b = all.is_true();
        return Ok(Saturation { thrust: b, roll: b, pitch: b, yaw: b });
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut s = Saturation::NONE;
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            let flag: bool = v.extract().map_err(|_| type_error(format!("saturation[{key:?}] must be a bool")))?;
            match key.as_str() {
                "thrust" => s.thrust = flag,
                "roll" => s.roll = flag,
                "pitch" => s.pitch = flag,
                "yaw" => s.yaw = flag,
                _ => {
                    return Err(type_error(format!(
                        "saturation has no channel {key:?}; channels: thrust, roll, pitch, yaw"
                    )))
                }
            }
        }
        return Ok(s);
    }
    Err(type_error("saturation must be None, a bool, an Actuation or a dict of thrust/roll/pitch/yaw bools"))
}

/// `"small_rate"` or `"body_rates"` as the core's kinematics.
pub fn kinematics_arg(name: &str) -> PyResult<AttitudeKinematics> {
    match name {
        "small_rate" => Ok(AttitudeKinematics::SmallRate),
        "body_rates" => Ok(AttitudeKinematics::BodyRates),
        other => Err(value_error(format!("kinematics is {other:?}: it must be \"small_rate\" or \"body_rates\""))),
    }
}

/// The name of a kinematics, as `kinematics_arg` reads it.
#[must_use]
pub fn kinematics_name(k: AttitudeKinematics) -> &'static str {
    match k {
        AttitudeKinematics::BodyRates => "body_rates",
        AttitudeKinematics::SmallRate => "small_rate",
    }
}

/// The item `key` of a mapping, `None` when absent or None (a dict without
/// raising KeyError: the per-tick path).
fn item<'py>(d: &Bound<'py, PyAny>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    let found = if let Ok(dict) = d.cast::<PyDict>() {
        dict.get_item(key)?
    } else if d.contains(key)? {
        Some(d.get_item(key)?)
    } else {
        None
    };
    Ok(found.filter(|v| !v.is_none()))
}

/// A 3-vector item of a reference point, finite, named `name`.
fn point_vector(d: &Bound<'_, PyAny>, key: &str, name: &str) -> PyResult<Option<Vector3<f64>>> {
    item(d, key)?.map(|v| Ok(finite_vector::<3>(&v, name)?.into())).transpose()
}

/// A scalar item of a reference point, finite, named `name`.
fn point_scalar(d: &Bound<'_, PyAny>, key: &str, name: &str) -> PyResult<Option<f64>> {
    item(d, key)?
        .map(|v| {
            let x: f64 = v.extract().map_err(|_| type_error(format!("{name} must be a float")))?;
            finite_scalar(x, name)
        })
        .transpose()
}

/// A per-tick reference point: a mapping with `position` (3) and optional
/// `velocity`, `acceleration` (3 each), `yaw`, `yaw_rate`, `yaw_accel`
/// (unknown keys refused), or rotorpy's flat-output dict (`x`, `x_dot`,
/// `x_ddot`, `yaw`, `yaw_dot`; its other keys ignored). Absent items are 0.
pub fn reference_point(obj: &Bound<'_, PyAny>) -> PyResult<ReferencePoint<f64>> {
    // A dict first: the generic Mapping check is an isinstance against the ABC.
    if !obj.is_instance_of::<PyDict>() && obj.cast::<pyo3::types::PyMapping>().is_err() {
        return Err(type_error(format!(
            "reference must be a mapping with 'position' (or rotorpy's flat output with 'x'), not {}",
            obj.get_type().name()?
        )));
    }
    let d = obj;
    let zero = Vector3::zeros();
    if let Some(position) = point_vector(d, "position", "reference.position")? {
        let point = ReferencePoint {
            position,
            velocity: point_vector(d, "velocity", "reference.velocity")?.unwrap_or(zero),
            acceleration: point_vector(d, "acceleration", "reference.acceleration")?.unwrap_or(zero),
            yaw: point_scalar(d, "yaw", "reference.yaw")?.unwrap_or(0.0),
            yaw_rate: point_scalar(d, "yaw_rate", "reference.yaw_rate")?.unwrap_or(0.0),
            yaw_accel: point_scalar(d, "yaw_accel", "reference.yaw_accel")?.unwrap_or(0.0),
        };
        if let Ok(dict) = d.cast::<PyDict>() {
            const KNOWN: [&str; 6] = ["position", "velocity", "acceleration", "yaw", "yaw_rate", "yaw_accel"];
            let mut found = 0;
            for key in KNOWN {
                found += usize::from(dict.contains(key)?);
            }
            if found != dict.len() {
                for k in dict.keys() {
                    let key: String = k.str()?.extract()?;
                    if !KNOWN.contains(&key.as_str()) {
                        return Err(type_error(format!(
                            "reference has no field {key:?}; fields: position, velocity, acceleration, yaw, yaw_rate, yaw_accel"
                        )));
                    }
                }
            }
        }
        return Ok(point);
    }
    if let Some(position) = point_vector(d, "x", "reference['x']")? {
        return Ok(ReferencePoint {
            position,
            velocity: point_vector(d, "x_dot", "reference['x_dot']")?.unwrap_or(zero),
            acceleration: point_vector(d, "x_ddot", "reference['x_ddot']")?.unwrap_or(zero),
            yaw: point_scalar(d, "yaw", "reference['yaw']")?.unwrap_or(0.0),
            yaw_rate: point_scalar(d, "yaw_dot", "reference['yaw_dot']")?.unwrap_or(0.0),
            yaw_accel: 0.0,
        });
    }
    Err(type_error("reference has no 'position' (nor rotorpy's 'x'): a point needs its position, metres, shape (3,)"))
}

/// A law the binding drives tick by tick: the tracking law or the cascade,
/// each with its command on a per-tick point.
pub trait PointLaw: Controller<f64> {
    /// The law's `command_to`: U_k tracking `point` for this tick.
    fn command_to(&mut self, t: f64, x: &State<f64>, omega_r: f64, point: &ReferencePoint<f64>) -> CoreResult<Self>;
}

impl PointLaw for Tracking<f64, AnyReference<f64>> {
    fn command_to(&mut self, t: f64, x: &State<f64>, omega_r: f64, point: &ReferencePoint<f64>) -> CoreResult<Self> {
        Tracking::command_to(self, t, x, omega_r, point)
    }
}

/// A law's command, or its error.
pub type CoreResult<L> = Result<<L as Controller<f64>>::Command, safb_core::Error>;

/// A law's reference from the constructor's `reference=` (default: hold
/// `initial_position`) and `initial_position=`: its spec, as `reference`
/// returns it, and the reference built.
pub fn law_reference(
    reference: Option<&Bound<'_, PyAny>>,
    initial_position: Option<&Bound<'_, PyAny>>,
) -> PyResult<(ReferenceSpec<f64>, AnyReference<f64>)> {
    let spec = match reference {
        Some(r) if !r.is_none() => reference_spec(r)?,
        _ => ReferenceSpec::default(),
    };
    let p = match initial_position {
        Some(p) => finite_vector::<3>(p, "initial_position")?,
        None => [0.0; 3],
    };
    let built = spec.build(&p.into()).py()?;
    Ok((spec, built))
}

/// `command(t, x, *, omega_r, reference)`: U_k on the law's own reference,
/// or on the tick's set-point `reference` when given.
pub fn tick_command<L: PointLaw>(
    law: &mut L,
    t: FloatArg,
    x: &Bound<'_, PyAny>,
    omega_r: FloatArg,
    reference: Option<&Bound<'_, PyAny>>,
) -> PyResult<L::Command> {
    let t = finite_scalar(t.get("t")?, "t")?;
    let x = crate::convert::state(x, "x")?;
    match reference {
        Some(r) if !r.is_none() => law.command_to(t, &x, omega_r.get("omega_r")?, &reference_point(r)?),
        _ => law.command(t, &x, omega_r.get("omega_r")?),
    }
    .py()
}

/// `adapt(command, applied, saturation)`: the inputs delivered (default:
/// the command's) and which channels saturated.
pub fn adapt_law<L: Controller<f64>>(
    law: &mut L,
    command: &L::Command,
    applied: Option<&Bound<'_, PyAny>>,
    saturation: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let applied = match applied {
        Some(a) if !a.is_none() => input(a, "applied")?,
        _ => L::input(command),
    };
    let saturation = saturation_arg(saturation)?;
    law.adapt(command, &applied, &saturation).py()
}

/// The getters of a law's command pyclass (its `inner` a core command):
/// U_k, the limit flags, and what an autopilot reads off it (the wrench,
/// the collective thrust, the attitude set-point, the body-rate and
/// body-acceleration set-points), each computed when read.
macro_rules! command_outputs {
    ($class:ty, $name:literal) => {
        #[pymethods]
        impl $class {
            /// U1…U4, the commanded inputs.
            #[getter]
            fn input<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                array1(py, &self.inner.input.to_array())
            }
            /// The thrust vector was cut to the tilt limit.
            #[getter]
            fn tilt_limited(&self) -> bool {
                self.inner.tilt_limited
            }
            /// The thrust was cut to its cap (or, the cascade's, its floor).
            #[getter]
            fn thrust_capped(&self) -> bool {
                self.inner.thrust_capped
            }
            /// (T [N], τx, τy, τz [N·m]) = (U1, L·U2, L·U3, U4), L the nominal roll lever.
            #[getter]
            fn wrench<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                array1(py, self.inner.wrench().as_slice())
            }
            /// U1, the collective thrust along body z [N].
            #[getter]
            fn collective_thrust(&self) -> f64 {
                self.inner.collective_thrust()
            }
            /// (φ_d, θ_d, ψ_d) [rad], Z-Y-X, of the commanded thrust vector (the
            /// tracking law's φ_d, θ_d out of its command filters).
            #[getter]
            fn attitude_setpoint<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                array1(py, self.inner.attitude_setpoint().as_slice())
            }
            /// The attitude set-point as a unit quaternion (w, x, y, z) of
            /// Rz(ψ_d)·Ry(θ_d)·Rx(φ_d), body → inertial.
            #[getter]
            fn attitude_setpoint_quaternion<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                let q = self.inner.attitude_setpoint_quaternion();
                array1(py, &[q.w, q.i, q.j, q.k])
            }
            /// The same quaternion in (x, y, z, w) order (rotorpy's `cmd_q`, scipy's).
            #[getter]
            fn attitude_setpoint_quaternion_xyzw<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                let q = self.inner.attitude_setpoint_quaternion();
                array1(py, &[q.i, q.j, q.k, q.w])
            }
            /// The desired body rates [rad/s]: the tracking law's ω_d = W(η_d)⁻¹ η̇_d,
            /// the cascade's limited rate set-point ω_sp.
            #[getter]
            fn body_rate_setpoint<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                array1(py, self.inner.body_rate_setpoint().as_slice())
            }
            /// The desired body angular accelerations [rad/s²]: the tracking law's
            /// ω̇_d, the cascade's rate-loop demand α.
            #[getter]
            fn body_acceleration_setpoint<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
                array1(py, self.inner.body_acceleration_setpoint().as_slice())
            }

            fn __repr__(&self) -> String {
                let flag = |b: bool| if b { "True" } else { "False" };
                format!(
                    concat!($name, "(input={}, tilt_limited={}, thrust_capped={})"),
                    crate::types::py_list(&self.inner.input.to_array()),
                    flag(self.inner.tilt_limited),
                    flag(self.inner.thrust_capped)
                )
            }
        }
    };
}
pub(crate) use command_outputs;

/// The measurement of an autopilot's sensors as the laws' 12-state (the
/// paper's order, Euler-angle rates): position and velocity (inertial, z
/// up), the attitude quaternion (body → inertial) and the gyro's body
/// rates. Wraps the core's `state_of_body_measurement`.
///
/// Parameters
/// ----------
/// position, velocity : array_like of shape (3,)
///     Metres, metres per second.
/// quaternion : array_like of shape (4,)
///     Unit length (within 1e-3), in `quaternion_order`.
/// body_rates : array_like of shape (3,)
///     ω = (p, q, r), rad/s, body frame.
/// quaternion_order : {"wxyz", "xyzw"}, default "wxyz", keyword-only
///     "xyzw" is rotorpy's and scipy's order.
///
/// Returns
/// -------
/// numpy.ndarray of shape (12,)
///
/// Raises
/// ------
/// ValueError
///     A value that is not finite, a wrong shape, an unknown order.
/// SafbError
///     A quaternion that is not unit length (`attitude`), θ = ±90°.
#[pyfunction]
#[pyo3(signature = (position, velocity, quaternion, body_rates, *, quaternion_order = "wxyz"))]
pub fn state_from_body<'py>(
    py: Python<'py>,
    position: &Bound<'py, PyAny>,
    velocity: &Bound<'py, PyAny>,
    quaternion: &Bound<'py, PyAny>,
    body_rates: &Bound<'py, PyAny>,
    quaternion_order: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let p = finite_vector::<3>(position, "position")?;
    let v = finite_vector::<3>(velocity, "velocity")?;
    let [q0, q1, q2, q3] = finite_vector::<4>(quaternion, "quaternion")?;
    let w = finite_vector::<3>(body_rates, "body_rates")?;
    let q = match quaternion_order {
        "wxyz" => Quaternion::new(q0, q1, q2, q3),
        "xyzw" => Quaternion::new(q3, q0, q1, q2),
        other => return Err(value_error(format!("quaternion_order is {other:?}: it must be \"wxyz\" or \"xyzw\""))),
    };
    let x = safb_core::state_of_body_measurement(&p.into(), &v.into(), &q, &w.into())
        .map_err(|e| crate::errors::safb_error(format!("quaternion: {e}")))?;
    Ok(array1(py, &x.to_paper_array()))
}

#[pymethods]
impl PyTracking {
    #[new]
    #[pyo3(
        signature = (*, params = None, gains = None, reference = None, dt = FloatArg::new(1e-3), initial_position = None, kinematics = "small_rate"),
        text_signature = "(*, params=None, gains=None, reference=None, dt=1e-3, initial_position=None, kinematics='small_rate')"
    )]
    fn new(
        params: Option<PyParams>,
        gains: Option<&Bound<'_, PyAny>>,
        reference: Option<&Bound<'_, PyAny>>,
        dt: FloatArg,
        initial_position: Option<&Bound<'_, PyAny>>,
        kinematics: &str,
    ) -> PyResult<Self> {
        let kinematics = kinematics_arg(kinematics)?;
        let dt = dt.get("dt")?;
        let params = params.map_or_else(Params::paper, |p| p.inner);
        let gains = match gains {
            Some(g) if !g.is_none() => PyTrackingGains::from_any(g)?,
            _ => TrackingGains::default(),
        };
        let (spec, built) = law_reference(reference, initial_position)?;
        Ok(Self { inner: Tracking::new(params, gains, built, dt).py()?.with_kinematics(kinematics), spec })
    }

    /// U_k from the (measured) state. Advances the law's filters and
    /// reference by one tick (not its estimates): call it once per tick,
    /// then `adapt`.
    ///
    /// Parameters
    /// ----------
    /// t : float
    ///     t_k, seconds.
    /// x : State or array_like of shape (12,)
    ///     x_k in the paper's order.
    /// omega_r : float, default 0.0, keyword-only
    ///     Ωr_k, the residual rotor speed, rad/s (0 when unknown, as on a
    ///     vehicle without rotor-speed sensing: the gyroscopic terms drop).
    /// reference : mapping, optional, keyword-only
    ///     This tick's set-point in place of the law's own reference (which
    ///     is then neither started nor advanced): `position` (3) and
    ///     optionally `velocity`, `acceleration` (3), `yaw`, `yaw_rate`,
    ///     `yaw_accel`; or rotorpy's flat output (`x`, `x_dot`, `x_ddot`,
    ///     `yaw`, `yaw_dot`, other keys ignored). Tracked as given (a jump
    ///     is a step of the position error; shaping is the caller's); the
    ///     tick's diagnostics and `reference_position(t)` score against it.
    ///
    /// Returns
    /// -------
    /// TrackingCommand
    ///
    /// Raises
    /// ------
    /// SafbError
    ///     A state the law cannot command (the law is left as it was).
    /// ValueError
    ///     A time or a reference value that is not finite (named).
    /// TypeError
    ///     A reference without a position, or with an unknown field.
    #[pyo3(
        signature = (t, x, *, omega_r = FloatArg::new(0.0), reference = None),
        text_signature = "($self, t, x, *, omega_r=0.0, reference=None)"
    )]
    fn command(
        &mut self,
        t: FloatArg,
        x: &Bound<'_, PyAny>,
        omega_r: FloatArg,
        reference: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyTrackingCommand> {
        Ok(PyTrackingCommand { inner: tick_command(&mut self.inner, t, x, omega_r, reference)? })
    }

    /// Advances the estimates and integral states with what the plant
    /// really got.
    ///
    /// Parameters
    /// ----------
    /// command : TrackingCommand
    ///     What `command` returned this tick.
    /// applied : array_like of shape (4,), optional
    ///     U1…U4 as delivered (default: the command's).
    /// saturation : None, bool, Actuation or dict, optional
    ///     Which channels saturated: None (none), a bool (all or none), an
    ///     `Actuation`, or a dict of thrust/roll/pitch/yaw bools.
    ///
    /// Raises
    /// ------
    /// SafbError
    ///     An adaptation that would leave the estimates non-finite (the law
    ///     is left as it was).
    #[pyo3(signature = (command, applied = None, saturation = None))]
    fn adapt(
        &mut self,
        command: &PyTrackingCommand,
        applied: Option<&Bound<'_, PyAny>>,
        saturation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        adapt_law(&mut self.inner, &command.inner, applied, saturation)
    }

    /// The outer loop's adaptation alone, when the command's attitude
    /// set-point and collective thrust feed another attitude loop: the
    /// altitude channel with the thrust delivered and the x, y integrals;
    /// the attitude channels' estimates are left as they are.
    ///
    /// Parameters
    /// ----------
    /// command : TrackingCommand
    ///     What `command` returned this tick.
    /// applied_thrust : float, optional
    ///     The collective thrust delivered, N (default: the command's).
    /// saturation : None, bool, Actuation or dict, optional
    ///     As in `adapt`: `thrust` freezes the altitude channel, `roll`,
    ///     `pitch` the x, y integrals.
    ///
    /// Raises
    /// ------
    /// SafbError
    ///     A non-finite thrust or an overflow (the law is left as it was).
    #[pyo3(signature = (command, applied_thrust = None, saturation = None))]
    fn adapt_outer_loop(
        &mut self,
        command: &PyTrackingCommand,
        applied_thrust: Option<f64>,
        saturation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let thrust = applied_thrust.unwrap_or(command.inner.input.thrust);
        let saturation = saturation_arg(saturation)?;
        self.inner.adapt_outer_loop(&command.inner, thrust, &saturation).py()
    }

    /// One tick without a mixer: `command` then `adapt` with U_k itself, no
    /// saturation.
    ///
    /// Parameters
    /// ----------
    /// t : float
    ///     t_k, seconds.
    /// x : State or array_like of shape (12,)
    ///     x_k in the paper's order.
    /// omega_r : float, default 0.0, keyword-only
    ///     Ωr_k, rad/s (0 when unknown).
    /// reference : mapping, optional, keyword-only
    ///     This tick's set-point, as in `command`.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray of shape (4,)
    ///     U1…U4.
    #[pyo3(
        signature = (t, x, *, omega_r = FloatArg::new(0.0), reference = None),
        text_signature = "($self, t, x, *, omega_r=0.0, reference=None)"
    )]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        t: FloatArg,
        x: &Bound<'py, PyAny>,
        omega_r: FloatArg,
        reference: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let cmd = self.command(t, x, omega_r, reference)?;
        adapt_law(&mut self.inner, &cmd.inner, None, None)?;
        Ok(array1(py, &cmd.inner.input.to_array()))
    }

    /// φ̂1…φ̂10, d̂φ, d̂θ, d̂ψ (13), a new array; assign 13 values to replace
    /// them (clamped into their bounds).
    #[getter]
    fn get_estimates<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.estimates())
    }

    #[setter]
    fn set_estimates(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = finite_vector::<13>(value, "estimates")?;
        self.inner.set_estimates(&v).py()
    }

    /// The estimates' names: phi1…phi10, d_phi, d_theta, d_psi.
    #[getter]
    fn estimate_names<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.inner.estimate_names())
    }

    /// The projection bounds of the 13 estimates: `(lower, upper)`.
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let (lo, hi) = self.inner.bounds();
        (array1(py, &lo), array1(py, &hi))
    }

    /// The dead zones e2₀ of roll, pitch, yaw and altitude.
    #[getter]
    fn dead_zones<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.dead_zones())
    }

    /// The flags and internal states after the last tick, as a dict:
    /// `tracking_error`, `sliding_surface`, `integral` (roll, pitch, yaw,
    /// altitude, x, y), `lyapunov_tracking`, `channels` (per roll, pitch,
    /// yaw, altitude: `frozen`, `on_bound`, `in_dead_zone`), `tilt_limited`,
    /// `thrust_capped`, and the summaries `frozen`, `on_bound`, `in_dead_zone`.
    #[getter]
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = self.inner.diagnostics();
        let dict = section_dict(py, &d)?;
        dict.set_item("frozen", d.frozen())?;
        dict.set_item("on_bound", d.on_bound())?;
        dict.set_item("in_dead_zone", d.in_dead_zone())?;
        Ok(dict)
    }

    /// The unshaped reference position at time `t` (seconds), metres, shape (3,).
    fn reference_position<'py>(&self, py: Python<'py>, t: FloatArg) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = finite_scalar(t.get("t")?, "t")?;
        Ok(array1(py, self.inner.reference_position(t).unwrap_or_default().as_slice()))
    }

    /// Each channel's V of MODEL.md §6.1 (roll, pitch, yaw, altitude).
    ///
    /// Parameters
    /// ----------
    /// x : State or array_like of shape (12,)
    ///     The state, paper order.
    /// truth : Params, Quadrotor or array_like of shape (13,), keyword-only
    ///     The true estimates (from a `Params` or `Quadrotor`, d = 0).
    ///
    /// Returns
    /// -------
    /// numpy.ndarray of shape (4,)
    #[pyo3(signature = (x, *, truth))]
    fn lyapunov<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        truth: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = finite_state(x, "x")?;
        Ok(array1(py, &self.inner.lyapunov(&x, &truth_arg(truth)?)))
    }

    /// The nominal parameters.
    #[getter]
    fn params(&self) -> PyParams {
        PyParams { inner: *self.inner.nominal() }
    }

    /// The gains.
    #[getter]
    fn gains(&self) -> PyTrackingGains {
        PyTrackingGains { inner: *self.inner.gains() }
    }

    /// The reference, as a `safb.reference` object.
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        reference_object(py, &self.spec)
    }

    /// The control period dt [s].
    #[getter]
    fn dt(&self) -> f64 {
        Controller::dt(&self.inner)
    }

    /// The attitude kinematics the law runs on: "small_rate" (MODEL.md
    /// §6.1, the paper's plant) or "body_rates" (§9.3, a rigid body).
    #[getter]
    fn kinematics(&self) -> &'static str {
        kinematics_name(self.inner.kinematics())
    }

    fn __copy__(&self) -> Self {
        Self { inner: self.inner.clone(), spec: self.spec.clone() }
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.__copy__()
    }

    #[allow(clippy::unused_self)] // a method, so that pickle finds it
    fn __reduce__(&self) -> PyResult<()> {
        Err(type_error("a Tracking controller cannot be pickled (its filter and integral states are not restorable); copy.deepcopy works"))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "Tracking(params={}, gains={}, reference={}, dt={}, kinematics={:?})",
            self.params().__repr__(),
            self.gains().__repr__(py)?,
            self.reference(py)?.repr()?,
            py_float(self.dt()),
            self.kinematics()
        ))
    }
}

/// One tick's command U_k of the tracking law, with what `Tracking.adapt`
/// needs and what an autopilot reads off it.
#[pyclass(name = "TrackingCommand", module = "safb", frozen)]
pub struct PyTrackingCommand {
    inner: TrackingCommand<f64>,
}

command_outputs!(PyTrackingCommand, "TrackingCommand");
