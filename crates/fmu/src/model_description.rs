//! `modelDescription.xml` of an FMU (FMI 2.0, Co-Simulation), written from the
//! [`FmuSpec`] whose variables the binary serves. Written by hand: a flat document of
//! attributes, which needs only attribute escaping; fmpy's validation (the standard's XML
//! schema and its rules) checks it in the tests.

use std::fmt::Write;

use crate::spec::{Causality, FmuSpec, Kind, Variable};

/// The units the model description defines: name, SI base-unit exponents
/// `(kg, m, s)`, and display units `(name, factor)` with `value_display = factor · value`.
/// A unit: its name, `(kg, m, s)` exponents and display units.
type UnitDef = (&'static str, [i32; 3], &'static [(&'static str, f64)]);

const UNITS: &[UnitDef] = &[
    ("m", [0, 1, 0], &[("mm", 1000.0)]),
    ("m/s", [0, 1, -1], &[]),
    ("N", [1, 1, -2], &[("kN", 1e-3)]),
    ("W", [1, 2, -3], &[]),
    ("Pa", [1, -1, -2], &[("bar", 1e-5)]),
    ("m2", [0, 2, 0], &[("mm2", 1e6)]),
    ("m3", [0, 3, 0], &[("cm3", 1e6)]),
    ("kg/m3", [1, -3, 0], &[]),
    ("1/Pa", [-1, 1, 2], &[]),
    ("N.s/m", [1, 0, -1], &[]),
];

/// The display unit of a variable's unit, where one reads better (pressures in bar).
fn display_unit(unit: &str) -> Option<&'static str> {
    match unit {
        "Pa" => Some("bar"),
        _ => None,
    }
}

/// `text` escaped for an XML attribute value, in ASCII (the units' superscripts and the
/// dashes spelt out: older importers read the file in a Windows code page).
fn attr(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '²' => out.push('2'),
            '³' => out.push('3'),
            '–' | '—' => out.push('-'),
            '≤' => out.push_str("&lt;="),
            '≥' => out.push_str("&gt;="),
            'Ł' => out.push('L'),
            'ł' => out.push('l'),
            c if !c.is_ascii() => out.push('?'),
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\n' => out.push_str("&#10;"),
            _ => out.push(c),
        }
    }
    out
}

/// A number as the model description writes it (Rust's shortest round-trip form, which XML
/// Schema's `double` reads back to the same bits).
fn num(x: f64) -> String {
    format!("{x:?}")
}

/// The `modelDescription.xml` of `spec`, with `model_identifier` (the binary's file name
/// without `.so`) and the generation tool's name.
pub fn model_description(spec: &FmuSpec, model_identifier: &str, tool: &str) -> String {
    let vars = spec.variables();
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="{}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        attr(&spec.model_name),
        attr(&spec.guid),
        attr(&format!(
            "qcar damper `{}` ({}): stroke x and velocity v in (positive in rebound), force F \
             out (positive in rebound){}",
            spec.model_name,
            spec.damper.model_label(),
            if spec.damper.is_twin_tube() {
                ", the chamber pressures and a cavitation indicator"
            } else {
                ""
            }
        )),
        attr(tool)
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false">"#,
        attr(model_identifier)
    );
    let _ = writeln!(x, "  </CoSimulation>");
    let used: Vec<&str> = vars.iter().filter_map(|v| v.unit).collect();
    let _ = writeln!(x, "  <UnitDefinitions>");
    for (name, [kg, m, s], displays) in UNITS.iter().filter(|u| used.contains(&u.0)) {
        let mut base = String::new();
        for (unit, e) in [("kg", kg), ("m", m), ("s", s)] {
            if *e != 0 {
                let _ = write!(base, r#" {unit}="{e}""#);
            }
        }
        if displays.is_empty() {
            let _ = writeln!(
                x,
                r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#,
                attr(name)
            );
        } else {
            let _ = writeln!(x, r#"    <Unit name="{}">"#, attr(name));
            let _ = writeln!(x, r#"      <BaseUnit{base}/>"#);
            for (d, factor) in displays.iter() {
                let _ = writeln!(
                    x,
                    r#"      <DisplayUnit name="{}" factor="{}"/>"#,
                    attr(d),
                    num(*factor)
                );
            }
            let _ = writeln!(x, "    </Unit>");
        }
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
    let _ = writeln!(
        x,
        r#"  <LogCategories>
    <Category name="logStatusWarning" description="warnings: a chamber pressure below 10 kPa (cavitation, outside the model)"/>
    <Category name="logStatusError" description="errors: a refused call, parameter or step"/>
    <Category name="logStatusFatal" description="internal errors"/>
    <Category name="logAll" description="instantiation and every communication step"/>
  </LogCategories>"#
    );
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="1.0" stepSize="0.001"/>"#
    );
    let _ = writeln!(x, "  <ModelVariables>");
    for v in &vars {
        write_variable(&mut x, v);
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let outputs: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    let _ = writeln!(x, "    <Outputs>");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
    }
    let _ = writeln!(x, "    </Outputs>");
    let _ = writeln!(x, "    <InitialUnknowns>");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
    }
    let _ = writeln!(x, "    </InitialUnknowns>");
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

fn write_variable(x: &mut String, v: &Variable) {
    let (causality, variability) = match (v.causality, v.kind) {
        (Causality::Input, _) => ("input", "continuous"),
        (Causality::Output, Kind::Real) => ("output", "continuous"),
        (Causality::Output, Kind::Boolean) => ("output", "discrete"),
        (Causality::Parameter, _) => ("parameter", "fixed"),
    };
    let initial = match v.causality {
        Causality::Parameter => r#" initial="exact""#,
        _ => "",
    };
    let _ = writeln!(
        x,
        r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{causality}" variability="{variability}"{initial}>"#,
        attr(&v.name),
        v.vr,
        attr(&v.description)
    );
    match v.kind {
        Kind::Real => {
            let mut a = String::new();
            if let Some(u) = v.unit {
                let _ = write!(a, r#" unit="{}""#, attr(u));
                if let Some(d) = display_unit(u) {
                    let _ = write!(a, r#" displayUnit="{d}""#);
                }
            }
            if let Some(s) = v.start {
                let _ = write!(a, r#" start="{}""#, num(s));
            }
            let _ = writeln!(x, "      <Real{a}/>");
        }
        Kind::Boolean => {
            let _ = writeln!(x, "      <Boolean/>");
        }
    }
    let _ = writeln!(x, "    </ScalarVariable>");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::FmuDamper;

    #[test]
    fn every_variable_is_declared_once_with_a_defined_unit() {
        let spec = FmuSpec {
            guid: "{g}".into(),
            model_name: "a <b> & \"c\"".into(),
            damper: FmuDamper::TwinTube {
                params: damper::TwinTubeParams::paper(),
                orifice_law: damper::OrificeLaw::default(),
            },
            rtol: 1e-6,
        };
        let xml = model_description(&spec, "qcar_x", "qcar test");
        assert!(
            xml.contains(r#"modelName="a &lt;b&gt; &amp; &quot;c&quot;""#),
            "{xml}"
        );
        let vars = spec.variables();
        let mut refs: Vec<(bool, u32)> =
            vars.iter().map(|v| (v.kind == Kind::Real, v.vr)).collect();
        refs.sort();
        refs.dedup();
        assert_eq!(
            refs.len(),
            vars.len(),
            "value references are unique per type"
        );
        for v in &vars {
            let decl = format!(r#"<ScalarVariable name="{}" "#, v.name);
            assert_eq!(xml.matches(&decl).count(), 1, "{}", v.name);
            if let Some(u) = v.unit {
                assert!(xml.contains(&format!(r#"<Unit name="{u}">"#)), "unit {u}");
            }
        }
        // the paper's p0 as its start value, bit for bit
        assert!(xml.contains(r#"start="600000.0""#));
        // outputs: F, power, p_A, p_B, p_C, p_min, cavitation
        assert_eq!(xml.matches("<Unknown index=").count(), 2 * 7);
    }
}
