//! What a scene is checked for before anything is built.

use super::*;

impl Scene {
    /// Check everything that can be checked without building: ranges of
    /// numbers, names, dimensions of lists. Errors name the field.
    pub fn validate(&self) -> Result<(), Error> {
        if !(1..=3).contains(&self.dimension) {
            return Err(Error::invalid("dimension", format!("must be 1, 2 or 3, got {}", self.dimension)));
        }
        let d = self.dimension;
        validate_name(&self.name)?;
        self.validate_grid(d)?;
        self.validate_bodies(d)?;
        self.validate_numerics()?;
        self.validate_conditions(d)?;
        self.validate_effects(d)?;
        self.validate_run(d)
    }

    /// The grid: a cell, and a box or a padding.
    fn validate_grid(&self, d: usize) -> Result<(), Error> {
        positive("grid.cell", self.grid.cell)?;
        match (&self.grid.lo, &self.grid.hi, self.grid.pad_cells) {
            (Some(lo), Some(hi), None) => {
                coords("grid.lo", lo, d)?;
                coords("grid.hi", hi, d)?;
            }
            (None, None, pad) => {
                if let Some(p) = pad
                    && !(p >= 0.0 && p.is_finite())
                {
                    return Err(Error::invalid("grid.pad_cells", format!("must be non-negative, got {p}")));
                }
            }
            _ => return Err(Error::invalid("grid", "give `lo` and `hi`, or neither (and optionally `pad_cells`)")),
        }
        Ok(())
    }

    /// Materials, bodies and regions.
    fn validate_bodies(&self, d: usize) -> Result<(), Error> {
        if self.materials.is_empty() {
            return Err(Error::invalid("materials", "define at least one material"));
        }
        for (name, m) in &self.materials {
            let p = format!("materials.{name}");
            positive(&format!("{p}.density"), m.density())?;
            let (young, poisson, idealisation) = match m {
                MaterialSpec::LinearElastic { young, poisson, idealisation, .. } => (young, poisson, idealisation),
                MaterialSpec::J2Plastic { young, poisson, idealisation, .. }
                | MaterialSpec::DruckerPrager { young, poisson, idealisation, .. } => {
                    // The model's constructor is where its constants are checked.
                    let probe = probe_elastic(*idealisation);
                    let checked = match m.j2_plastic(probe) {
                        Some(j2) => j2.map(|_| ()),
                        None => m.drucker_prager(probe).expect("a Drucker–Prager material").map(|_| ()),
                    };
                    checked.map_err(|e| e.rebase("material", &p))?;
                    (young, poisson, idealisation)
                }
                MaterialSpec::Custom { params, .. } => {
                    if let Some((k, v)) = params.iter().find(|(_, v)| !v.is_finite()) {
                        return Err(Error::invalid(format!("{p}.params.{k}"), format!("must be finite, got {v}")));
                    }
                    continue;
                }
            };
            positive(&format!("{p}.young"), *young)?;
            if !(*poisson > -1.0 && *poisson < 0.5) {
                return Err(Error::invalid(format!("{p}.poisson"), format!("must lie in (-1, 0.5), got {poisson}")));
            }
            let allowed: &[Idealisation] = match d {
                1 => &[Idealisation::Bar],
                2 => &[Idealisation::PlaneStrain, Idealisation::PlaneStress],
                _ => &[Idealisation::Solid],
            };
            if let Some(i) = idealisation
                && !allowed.contains(i)
            {
                return Err(Error::invalid(
                    format!("{p}.idealisation"),
                    format!("{i:?} is not a {d}-D idealisation (allowed: {allowed:?})"),
                ));
            }
        }
        if self.bodies.is_empty() {
            return Err(Error::invalid("bodies", "define at least one body"));
        }
        for (i, b) in self.bodies.iter().enumerate() {
            if !self.materials.contains_key(&b.material) {
                let names: Vec<&String> = self.materials.keys().collect();
                return Err(Error::invalid(
                    format!("bodies[{i}].material"),
                    format!("unknown material `{}` (defined: {names:?})", b.material),
                ));
            }
            positive(&format!("bodies[{i}].spacing"), b.spacing)?;
            // The cell is also the SPH support radius: neighbours per particle
            // grow as (cell/spacing)^D, and below one spacing there are none.
            let ratio = self.grid.cell / b.spacing;
            if !(1.0 - 1e-9..=MAX_SPACINGS_PER_CELL).contains(&ratio) {
                return Err(Error::invalid(
                    format!("bodies[{i}].spacing"),
                    format!(
                        "the grid cell ({} m, also the SPH support radius) spans {ratio:.3} spacings of {} m; it must span 1 to {MAX_SPACINGS_PER_CELL} (2 is the usual choice)",
                        self.grid.cell, b.spacing
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Time step, re-typing and the node-mass cut-off.
    fn validate_numerics(&self) -> Result<(), Error> {
        positive("numerics.courant", self.numerics.courant)?;
        if let Some(dt) = self.numerics.dt {
            positive("numerics.dt", dt)?;
        }
        if self.retype && self.regions.is_empty() {
            return Err(Error::invalid(
                "retype",
                "re-typing assigns the scheme of the region a particle is in: name at least one region",
            ));
        }
        if !(0.0..1.0).contains(&self.numerics.node_mass_cutoff) {
            return Err(Error::invalid(
                "numerics.node_mass_cutoff",
                format!("must be a fraction of a particle's mass in [0, 1), got {}", self.numerics.node_mass_cutoff),
            ));
        }
        Ok(())
    }

    /// Boundary and initial conditions.
    fn validate_conditions(&self, d: usize) -> Result<(), Error> {
        let selection = |path: String, s: &SelectSpec| -> Result<(), Error> {
            match s {
                SelectSpec::Layers { layers } if layers.axis >= d => Err(Error::invalid(
                    format!("{path}.layers.axis"),
                    format!("must be below {d}, got {}", layers.axis),
                )),
                SelectSpec::Layers { layers } if layers.count == 0 => {
                    Err(Error::invalid(format!("{path}.layers.count"), "must be at least 1"))
                }
                _ => Ok(()),
            }
        };
        for (i, t) in self.traction.iter().enumerate() {
            selection(format!("traction[{i}].where"), &t.select)?;
            coords(&format!("traction[{i}].normal"), &t.normal, d)?;
            finite(&format!("traction[{i}].stress"), t.stress)?;
            if let Some(shear) = &t.shear {
                let path = format!("traction[{i}].shear");
                coords(&path, shear, d)?;
                if let Some(axis) = t.normal.iter().position(|&n| n != 0.0)
                    && shear[axis] != 0.0
                {
                    return Err(Error::invalid(
                        path,
                        format!(
                            "is the traction along the face: its component along the normal (axis {axis}) must be 0, got {}; `stress` is the normal part",
                            shear[axis]
                        ),
                    ));
                }
            }
            ramp(&format!("traction[{i}].ramp"), &t.ramp)?;
        }
        for (i, v) in self.viscous_boundary.iter().enumerate() {
            selection(format!("viscous_boundary[{i}].where"), &v.select)?;
            let path = format!("viscous_boundary[{i}].normal");
            coords(&path, &v.normal, d)?;
            if v.normal.iter().filter(|&&c| c != 0.0).count() != 1
                || v.normal.iter().any(|&c| c != 0.0 && c.abs() != 1.0)
            {
                return Err(Error::invalid(path, "must be a unit vector along a coordinate axis, e.g. [1.0, 0.0]"));
            }
        }
        for (i, l) in self.layer_stress.iter().enumerate() {
            selection(format!("layer_stress[{i}].where"), &l.select)?;
            if l.stress.len() != d || l.stress.iter().any(|r| r.len() != d) {
                return Err(Error::invalid(
                    format!("layer_stress[{i}].stress"),
                    format!("must be {d} rows of {d} numbers"),
                ));
            }
            for row in &l.stress {
                coords(&format!("layer_stress[{i}].stress"), row, d)?;
            }
            ramp(&format!("layer_stress[{i}].ramp"), &l.ramp)?;
        }
        for (i, v) in self.particle_velocity.iter().enumerate() {
            selection(format!("particle_velocity[{i}].where"), &v.select)?;
            coords(&format!("particle_velocity[{i}].velocity"), &v.velocity, d)?;
            ramp(&format!("particle_velocity[{i}].ramp"), &v.ramp)?;
            if let Some(axes) = &v.axes {
                let path = format!("particle_velocity[{i}].axes");
                if axes.is_empty() {
                    return Err(Error::invalid(path, "name at least one axis (or leave `axes` out for all)"));
                }
                if let Some(a) = axes.iter().find(|&&a| a >= d) {
                    return Err(Error::invalid(path, format!("must be below {d}, got {a}")));
                }
                if (1..axes.len()).any(|k| axes[..k].contains(&axes[k])) {
                    return Err(Error::invalid(path, "an axis is named twice"));
                }
            }
        }
        for (i, v) in self.initial_velocity.iter().enumerate() {
            if let Some(sel) = &v.select {
                selection(format!("initial_velocity[{i}].where"), sel)?;
            }
            match &v.expression {
                None => coords(&format!("initial_velocity[{i}].velocity"), &v.velocity, d)?,
                Some(e) => {
                    let path = format!("initial_velocity[{i}].expression");
                    if !v.velocity.is_empty() || v.sine.is_some() {
                        return Err(Error::invalid(path, "replaces `velocity` and `sine`: give one or the other"));
                    }
                    expressions(&path, e, d)?;
                }
            }
            if let Some(s) = &v.sine {
                if s.axis >= d {
                    return Err(Error::invalid(
                        format!("initial_velocity[{i}].sine.axis"),
                        format!("must be below {d}, got {}", s.axis),
                    ));
                }
                if !(s.wavenumber.is_finite() && s.phase.is_finite()) {
                    return Err(Error::invalid(
                        format!("initial_velocity[{i}].sine"),
                        "wavenumber and phase must be finite",
                    ));
                }
            }
        }
        for (i, s) in self.initial_stress.iter().enumerate() {
            if let Some(sel) = &s.select {
                selection(format!("initial_stress[{i}].where"), sel)?;
            }
            match &s.expression {
                None => {
                    let path = format!("initial_stress[{i}].stress");
                    matrix(&path, &s.stress, d)?;
                    if (0..d).any(|a| (0..a).any(|b| s.stress[a][b] != s.stress[b][a])) {
                        return Err(Error::invalid(path, "must be symmetric"));
                    }
                }
                Some(rows) => {
                    let path = format!("initial_stress[{i}].expression");
                    if !s.stress.is_empty() {
                        return Err(Error::invalid(path, "replaces `stress`: give one or the other"));
                    }
                    if rows.len() != d {
                        return Err(Error::invalid(path, format!("needs {d} rows, got {}", rows.len())));
                    }
                    for (r, row) in rows.iter().enumerate() {
                        expressions(&format!("{path}[{r}]"), row, d)?;
                    }
                }
            }
        }
        for (i, n) in self.node_velocity.iter().enumerate() {
            finite(&format!("node_velocity[{i}].value"), n.value)?;
            ramp(&format!("node_velocity[{i}].ramp"), &n.ramp)?;
            if n.axis >= d {
                return Err(Error::invalid(
                    format!("node_velocity[{i}].axis"),
                    format!("must be below {d}, got {}", n.axis),
                ));
            }
        }
        Ok(())
    }

    /// The effects and their constants.
    fn validate_effects(&self, d: usize) -> Result<(), Error> {
        if let Some(g) = &self.effects.gravity {
            coords("effects.gravity", g, d)?;
        }
        if let Some(av) = &self.effects.artificial_viscosity {
            non_negative("effects.artificial_viscosity.alpha", av.alpha)?;
            non_negative("effects.artificial_viscosity.beta", av.beta)?;
            positive("effects.artificial_viscosity.eps", av.eps)?;
        }
        if let Some(bv) = &self.effects.bulk_viscosity {
            bv.check("effects.bulk_viscosity")?;
        }
        for (i, l) in self.effects.absorbing_layer.iter().enumerate() {
            let path = format!("effects.absorbing_layer[{i}]");
            if l.axis >= d {
                return Err(Error::invalid(format!("{path}.axis"), format!("must be below {d}, got {}", l.axis)));
            }
            positive(&format!("{path}.width"), l.width)?;
            if let Some(a) = l.strength {
                positive(&format!("{path}.strength"), a)?;
            }
        }
        if let Some(a) = &self.effects.artificial_stress {
            non_negative("effects.artificial_stress.epsilon", a.epsilon)?;
            if !(1..=16).contains(&a.exponent) {
                return Err(Error::invalid(
                    "effects.artificial_stress.exponent",
                    format!("must lie in 1..=16 (4 is usual), got {}", a.exponent),
                ));
            }
        }
        if let Some(super::HourglassSpec::Custom(h)) = &self.effects.hourglass {
            non_negative("effects.hourglass.coefficient", h.coefficient)?;
            non_negative("effects.hourglass.stiffness", h.stiffness)?;
        }
        if let Some(c) = self.effects.damping
            && !(c >= 0.0 && c.is_finite())
        {
            return Err(Error::invalid("effects.damping", format!("must be non-negative, got {c}")));
        }
        Ok(())
    }

    /// How long to run, and the output.
    fn validate_run(&self, d: usize) -> Result<(), Error> {
        match (self.run.end_time, self.run.steps) {
            (Some(t), None) => positive("run.end_time", t)?,
            (None, Some(0)) => return Err(Error::invalid("run.steps", "must be at least 1")),
            (None, Some(_)) => {}
            _ => return Err(Error::invalid("run", "give exactly one of `end_time` and `steps`")),
        }
        for (i, p) in self.output.probe.iter().enumerate() {
            let path = format!("output.probe[{i}]");
            coords(&format!("{path}.from"), &p.from, d)?;
            coords(&format!("{path}.to"), &p.to, d)?;
            if !(2..=MAX_PROBE_POINTS).contains(&p.points) {
                return Err(Error::invalid(
                    format!("{path}.points"),
                    format!("must lie in 2..={MAX_PROBE_POINTS}, got {}", p.points),
                ));
            }
            if p.name.is_empty() || !p.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
                return Err(Error::invalid(format!("{path}.name"), "letters, digits, `_` and `-` only"));
            }
            if let Some(f) = p.fields.iter().find(|f| ProbeField::parse(f, d).is_none()) {
                return Err(Error::invalid(
                    format!("{path}.fields"),
                    format!(
                        "unknown field `{f}` in {d}-D (allowed: stress_ij, strain_ij, velocity_i, displacement_i with i, j among the first {d} of x, y, z; von_mises, density, scheme)"
                    ),
                ));
            }
        }
        if self.output.vtk_every == Some(0) {
            return Err(Error::invalid("output.vtk_every", "must be at least 1"));
        }
        if self.output.history_every == Some(0) {
            return Err(Error::invalid("output.history_every", "must be at least 1"));
        }
        if let Some(i) = self.output.probe.iter().position(|p| p.every == Some(0)) {
            return Err(Error::invalid(format!("output.probe[{i}].every"), "must be at least 1"));
        }
        Ok(())
    }
}

fn positive(path: &str, v: f64) -> Result<(), Error> {
    if v > 0.0 && v.is_finite() { Ok(()) } else { Err(Error::invalid(path, format!("must be positive, got {v}"))) }
}

fn finite(path: &str, v: f64) -> Result<(), Error> {
    if v.is_finite() { Ok(()) } else { Err(Error::invalid(path, format!("must be finite, got {v}"))) }
}

fn non_negative(path: &str, v: f64) -> Result<(), Error> {
    if v >= 0.0 && v.is_finite() { Ok(()) } else { Err(Error::invalid(path, format!("must be non-negative, got {v}"))) }
}

fn coords(path: &str, v: &[f64], d: usize) -> Result<(), Error> {
    if v.len() != d {
        return Err(Error::invalid(path, format!("needs {d} numbers (the scene's dimension), got {}", v.len())));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(Error::invalid(path, "every number must be finite"));
    }
    Ok(())
}

fn matrix(path: &str, m: &[Vec<f64>], d: usize) -> Result<(), Error> {
    if m.len() != d || m.iter().any(|r| r.len() != d) {
        return Err(Error::invalid(path, format!("must be {d} rows of {d} numbers")));
    }
    m.iter().try_for_each(|row| coords(path, row, d))
}

/// D expressions of position, each parsed now so that a malformed one is
/// refused when the scene is read.
fn expressions(path: &str, e: &[String], d: usize) -> Result<(), Error> {
    if e.len() != d {
        return Err(Error::invalid(path, format!("needs {d} expressions (the scene's dimension), got {}", e.len())));
    }
    super::expression::Expression::parse_all(e, d, path).map(|_| ())
}

fn ramp(path: &str, r: &RampSpec) -> Result<(), Error> {
    if !(r.rise >= 0.0 && r.rise.is_finite()) {
        return Err(Error::invalid(format!("{path}.rise"), format!("must be non-negative, got {}", r.rise)));
    }
    if let Some(h) = r.hold
        && !(h >= 0.0 && h.is_finite())
    {
        return Err(Error::invalid(format!("{path}.hold"), format!("must be non-negative, got {h}")));
    }
    Ok(())
}

/// Most points of a probe line (each is a row of its CSV).
const MAX_PROBE_POINTS: usize = 1_000_000;

/// Longest scene name: it names the default output folder.
const MAX_NAME_LEN: usize = 100;

/// A scene's name becomes the folder `out/NAME`: one path component of
/// letters, digits, `_`, `-` and `.`, not `.` or `..`.
fn validate_name(name: &str) -> Result<(), Error> {
    let ok = !name.is_empty()
        && name.len() <= MAX_NAME_LEN
        && name != "."
        && name != ".."
        && name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(Error::invalid(
            "name",
            format!(
                "`{name}` cannot name the output folder: 1 to {MAX_NAME_LEN} letters, digits, `_`, `-` or `.`, not `.` or `..`"
            ),
        ))
    }
}
