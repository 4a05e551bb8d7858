//! The checks of a study file ([`StudyFile::validate`], [`OptimiserSpec::validate`]): every
//! field in its range, the names unique, the runs, measures and references consistent, and
//! the study's size within its budget, each refusal naming its field.

use super::*;

impl StudyFile {
    /// Checks the fields of the file (not the files it names, read later).
    pub fn validate(&self) -> Result<()> {
        check_name("name", &self.name)?;
        self.validate_settings()?;
        qcar_core::formats::file_name::check_printable("description", &self.description)?;
        self.validate_variables()?;
        self.validate_runs()?;
        self.validate_objectives()?;
        self.validate_constraints()?;
        self.validate_references()?;
        self.validate_budget()
    }

    /// The study-wide settings: `solver_rtol`, `robustness`, `release`.
    fn validate_settings(&self) -> Result<()> {
        if let Some(rtol) = self.solver_rtol
            && !(rtol.is_finite() && (1e-10..=1e-2).contains(&rtol))
        {
            refuse!(
                "at `solver_rtol`: {}: allowed is a relative tolerance in [1e-10, 1e-2]",
                num(rtol)
            );
        }
        let r = &self.robustness;
        if !(r.tolerance.is_finite() && (r.tolerance == 0.0 || (1e-4..=0.5).contains(&r.tolerance)))
        {
            refuse!(
                "at `robustness.tolerance`: {}: allowed is a relative spread in [1e-4, 0.5] \
                 (0.01 % to 50 %), or 0 to turn the check off",
                num(r.tolerance)
            );
        }
        if r.corners > MAX_CORNERS {
            refuse!(
                "at `robustness.corners`: {}: at most {MAX_CORNERS}",
                r.corners
            );
        }
        let factors = &self.release.speed_factors;
        if factors.len() > MAX_SPEED_FACTORS {
            refuse!(
                "at `release.speed_factors`: {} factors: at most {MAX_SPEED_FACTORS}",
                factors.len()
            );
        }
        for (i, f) in factors.iter().enumerate() {
            if !(f.is_finite() && (0.1..=4.0).contains(f)) {
                refuse!(
                    "at `release.speed_factors[{i}]`: {}: allowed is a factor on the scenario's \
                     speed in [0.1, 4]",
                    num(*f)
                );
            }
            if factors[..i].contains(f) {
                refuse!("at `release.speed_factors[{i}]`: {f} is listed twice");
            }
        }
        Ok(())
    }

    /// The design variables: names, bounds, spacing, the parameters each sets (each by one
    /// variable).
    fn validate_variables(&self) -> Result<()> {
        if self.variables.is_empty() {
            refuse!("at `variables`: no design variable: give at least one");
        }
        if self.variables.len() > MAX_VARIABLES {
            refuse!(
                "at `variables`: {} variables: at most {MAX_VARIABLES}",
                self.variables.len()
            );
        }
        for (i, v) in self.variables.iter().enumerate() {
            let at = format!("variables[{i}]");
            check_name(&format!("{at}.name"), &v.name)?;
            if v.params.is_empty() {
                refuse!("at `{at}.params`: no parameter: name the damper parameters it sets");
            }
            if !(v.min.is_finite() && v.max.is_finite() && v.min < v.max) {
                refuse!(
                    "at `{at}`: bounds [{}, {}]: allowed are finite min < max",
                    num(v.min),
                    num(v.max)
                );
            }
            if v.spacing() == Spacing::Log && v.min <= 0.0 {
                refuse!(
                    "at `{at}.spacing`: log spacing needs min > 0 (`{}` has min = {})",
                    v.name,
                    num(v.min)
                );
            }
            if v.mode == VariableMode::Scale && !(v.min >= 1e-6 && v.max <= 1e6) {
                refuse!(
                    "at `{at}`: factors [{}, {}]: allowed is a scale factor in [1e-6, 1e6] of \
                     the base value",
                    num(v.min),
                    num(v.max)
                );
            }
            for (j, p) in v.params.iter().enumerate() {
                if v.params[..j].contains(p) {
                    refuse!("at `{at}.params[{j}]`: `{p}` is listed twice");
                }
            }
        }
        check_unique(
            "variable",
            self.variables
                .iter()
                .enumerate()
                .map(|(i, v)| (format!("variables[{i}].name"), v.name.as_str())),
        )?;
        // a parameter set by two variables would take the last one's value silently
        let mut owner: Vec<(&str, usize)> = Vec::new();
        for (i, v) in self.variables.iter().enumerate() {
            for p in &v.params {
                let p = match p.as_str() {
                    "delta2" => "delta1",
                    other => other,
                };
                if let Some((_, k)) = owner.iter().find(|(q, _)| *q == p) {
                    refuse!(
                        "at `variables[{i}].params`: `{p}` (or the δ1 + δ2 = 1 partner) is \
                         already set by `variables[{k}]`: each parameter by one variable"
                    );
                }
                owner.push((p, i));
            }
        }
        Ok(())
    }

    /// The scenarios and load cases, and the labels of their runs (`<scenario>-<load
    /// case>`), which must tell the runs apart.
    fn validate_runs(&self) -> Result<()> {
        if self.scenarios.is_empty() {
            refuse!("at `scenarios`: no scenario: give at least one road or the EUSAMA rig");
        }
        if self.scenarios.len() > MAX_SCENARIOS {
            refuse!(
                "at `scenarios`: {} scenarios: at most {MAX_SCENARIOS}",
                self.scenarios.len()
            );
        }
        for (i, s) in self.scenarios.iter().enumerate() {
            let at = format!("scenarios[{i}]");
            check_name(&format!("{at}.label"), &s.label)?;
            if !matches!(s.scenario, Value::String(_) | Value::Object(_)) {
                refuse!(
                    "at `{at}.scenario`: give a scenario file path (relative to the study file) \
                     or an inline scenario object"
                );
            }
            if !(s.weight.is_finite() && (1e-6..=1e6).contains(&s.weight)) {
                refuse!(
                    "at `{at}.weight`: {}: allowed is a weight in [1e-6, 1e6]",
                    num(s.weight)
                );
            }
        }
        check_unique(
            "scenario",
            self.scenarios
                .iter()
                .enumerate()
                .map(|(i, s)| (format!("scenarios[{i}].label"), s.label.as_str())),
        )?;
        if self.load_cases.len() > MAX_LOAD_CASES {
            refuse!(
                "at `load_cases`: {} load cases: at most {MAX_LOAD_CASES}",
                self.load_cases.len()
            );
        }
        for (i, l) in self.load_cases.iter().enumerate() {
            let at = format!("load_cases[{i}]");
            if !qcar_core::formats::file_name::is_plain_name(&l.name) || l.name.len() > 32 {
                refuse!(
                    "at `{at}.name`: {:?}: allowed are 1–32 letters, digits, `_`, `-`, `.` (not \
                     first)",
                    l.name
                );
            }
            // the vehicle checks the laden car against its stops; here only a range that
            // catches a unit slip (a tonne typed for a kilogram)
            if !(l.payload_kg.is_finite() && (-1e4..=1e4).contains(&l.payload_kg)) {
                refuse!(
                    "at `{at}.payload_kg`: {}: allowed is a mass in [-1e4, 1e4] kg added to the \
                     design load",
                    num(l.payload_kg)
                );
            }
            if !(l.weight.is_finite() && (1e-6..=1e6).contains(&l.weight)) {
                refuse!(
                    "at `{at}.weight`: {}: allowed is a weight in [1e-6, 1e6]",
                    num(l.weight)
                );
            }
        }
        check_unique(
            "load case",
            self.load_cases
                .iter()
                .enumerate()
                .map(|(i, l)| (format!("load_cases[{i}].name"), l.name.as_str())),
        )?;
        // the runs' labels `<scenario>-<load case>` must tell the runs apart
        let mut runs: Vec<(String, &str, &str)> = Vec::new();
        for s in &self.scenarios {
            for l in &self.load_cases {
                let label = format!("{}-{}", s.label, l.name);
                let key = label.to_ascii_lowercase();
                if let Some((_, sc, lc)) = runs.iter().find(|(k, ..)| *k == key) {
                    refuse!(
                        "at `load_cases`: the run `{label}` of scenario `{}` at load case `{}` \
                         has the label of the run of scenario `{sc}` at load case `{lc}` (labels \
                         are `<scenario>-<load case>`, ignoring case): rename a scenario or a \
                         load case",
                        s.label,
                        l.name
                    );
                }
                runs.push((key, &s.label, &l.name));
            }
        }
        Ok(())
    }

    /// The objectives: names, metrics, the scenarios and load cases they read.
    fn validate_objectives(&self) -> Result<()> {
        if self.objectives.is_empty() {
            refuse!("at `objectives`: no objective: give 1 to {MAX_OBJECTIVES}");
        }
        if self.objectives.len() > MAX_OBJECTIVES {
            refuse!(
                "at `objectives`: {} objectives: at most {MAX_OBJECTIVES}",
                self.objectives.len()
            );
        }
        for (i, o) in self.objectives.iter().enumerate() {
            let at = format!("objectives[{i}]");
            check_name(&format!("{at}.name"), &o.name)?;
            numeric_metric(&format!("{at}.metric"), &o.metric)?;
            self.check_labels(&format!("{at}.scenarios"), o.scenarios.as_deref())?;
            self.check_load_names(&format!("{at}.load_cases"), o.load_cases.as_deref())?;
        }
        check_unique(
            "objective",
            self.objectives
                .iter()
                .enumerate()
                .map(|(i, o)| (format!("objectives[{i}].name"), o.name.as_str())),
        )?;
        Ok(())
    }

    /// The constraints: metrics, bounds, the scenarios and load cases they read.
    fn validate_constraints(&self) -> Result<()> {
        if self.constraints.len() > MAX_CONSTRAINTS {
            refuse!(
                "at `constraints`: {} constraints: at most {MAX_CONSTRAINTS}",
                self.constraints.len()
            );
        }
        for (i, c) in self.constraints.iter().enumerate() {
            let at = format!("constraints[{i}]");
            numeric_metric(&format!("{at}.metric"), &c.metric)?;
            if let Some(n) = &c.name {
                qcar_core::formats::file_name::check_printable(&format!("{at}.name"), n)?;
                if n.is_empty() || n.len() > 64 {
                    refuse!("at `{at}.name`: allowed is a name of 1–64 characters");
                }
            }
            match (c.min, c.max) {
                (None, None) => refuse!("at `{at}`: give `min`, `max` or both"),
                (Some(lo), Some(hi)) if lo > hi => refuse!(
                    "at `{at}`: min {} > max {}: no value meets it",
                    num(lo),
                    num(hi)
                ),
                _ => {}
            }
            for (end, b) in [("min", c.min), ("max", c.max)] {
                if let Some(b) = b
                    && !b.is_finite()
                {
                    refuse!("at `{at}.{end}`: allowed is a finite number");
                }
            }
            self.check_labels(&format!("{at}.scenarios"), c.scenarios.as_deref())?;
            self.check_load_names(&format!("{at}.load_cases"), c.load_cases.as_deref())?;
        }
        Ok(())
    }

    /// The reference tunings' labels (`base` is the base tuning's).
    fn validate_references(&self) -> Result<()> {
        if self.references.len() > MAX_REFERENCES {
            refuse!(
                "at `references`: {} references: at most {MAX_REFERENCES}",
                self.references.len()
            );
        }
        for (i, r) in self.references.iter().enumerate() {
            check_name(&format!("references[{i}].label"), &r.label)?;
            if r.label.eq_ignore_ascii_case("base") {
                refuse!(
                    "at `references[{i}].label`: `base` is the base tuning's own label: choose \
                     another"
                );
            }
        }
        check_unique(
            "reference",
            self.references
                .iter()
                .enumerate()
                .map(|(i, r)| (format!("references[{i}].label"), r.label.as_str())),
        )?;
        Ok(())
    }

    /// The optimiser's settings and the number of simulations the study makes (at most
    /// [`MAX_SIMULATIONS`]).
    fn validate_budget(&self) -> Result<()> {
        self.optimiser.validate(self.variables.len())?;
        let runs = self.n_runs() as u64;
        let per_generation = (self.optimiser.population as u64) * runs;
        let total = per_generation
            .saturating_mul(u64::from(self.optimiser.generations) + 1)
            .saturating_add((self.references.len() as u64 + 1) * runs);
        if total > MAX_SIMULATIONS {
            refuse!(
                "at `optimiser`: ({} candidates × {} generations + {} references) × {runs} \
                 runs ({} scenarios × {} load cases) = {total} simulations: at most \
                 {MAX_SIMULATIONS} per study",
                self.optimiser.population,
                u64::from(self.optimiser.generations) + 1,
                self.references.len() + 1,
                self.scenarios.len(),
                self.load_cases.len().max(1)
            );
        }
        Ok(())
    }

    fn check_labels(&self, at: &str, labels: Option<&[String]>) -> Result<()> {
        let Some(labels) = labels else {
            return Ok(());
        };
        if labels.is_empty() {
            refuse!(
                "at `{at}`: an empty list: name at least one scenario, or leave it out for all"
            );
        }
        for (j, l) in labels.iter().enumerate() {
            if !self.scenarios.iter().any(|s| &s.label == l) {
                refuse!(
                    "at `{at}[{j}]`: no scenario `{l}`; the study's scenarios are: {}",
                    self.scenarios
                        .iter()
                        .map(|s| s.label.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            if labels[..j].contains(l) {
                refuse!("at `{at}[{j}]`: `{l}` is listed twice");
            }
        }
        Ok(())
    }

    fn check_load_names(&self, at: &str, names: Option<&[String]>) -> Result<()> {
        let Some(names) = names else {
            return Ok(());
        };
        if self.load_cases.is_empty() {
            refuse!("at `{at}`: the study has no `load_cases` to choose from");
        }
        if names.is_empty() {
            refuse!(
                "at `{at}`: an empty list: name at least one load case, or leave it out for all"
            );
        }
        for (j, n) in names.iter().enumerate() {
            if !self.load_cases.iter().any(|l| &l.name == n) {
                refuse!(
                    "at `{at}[{j}]`: no load case `{n}`; the study's load cases are: {}",
                    self.load_cases
                        .iter()
                        .map(|l| l.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            if names[..j].contains(n) {
                refuse!("at `{at}[{j}]`: `{n}` is listed twice");
            }
        }
        Ok(())
    }
}

impl OptimiserSpec {
    /// Checks the settings for `n_var` variables.
    pub fn validate(&self, n_var: usize) -> Result<()> {
        let p = self.population;
        if !(4..=MAX_POPULATION).contains(&p) || p % 2 == 1 {
            refuse!(
                "at `optimiser.population`: {p}: allowed is an even number, 4–{MAX_POPULATION}"
            );
        }
        if self.generations > MAX_GENERATIONS {
            refuse!(
                "at `optimiser.generations`: {}: allowed is 0–{MAX_GENERATIONS}",
                self.generations
            );
        }
        for (field, v) in [
            ("crossover_probability", Some(self.crossover_probability)),
            ("mutation_probability", self.mutation_probability),
        ] {
            if let Some(v) = v
                && !(0.0..=1.0).contains(&v)
            {
                refuse!("at `optimiser.{field}`: {}: allowed is 0–1", num(v));
            }
        }
        for (field, v) in [
            ("crossover_eta", self.crossover_eta),
            ("mutation_eta", self.mutation_eta),
        ] {
            if !(v.is_finite() && (0.0..=1000.0).contains(&v)) {
                refuse!("at `optimiser.{field}`: {}: allowed is 0–1000", num(v));
            }
        }
        if n_var == 0 {
            refuse!("at `variables`: no design variable");
        }
        Ok(())
    }
}
