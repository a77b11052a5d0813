//! `modelDescription.xml` for FMI 2.0 (schema `fmi2ModelDescription.xsd`).

use std::fmt::Write;

use crate::variables::{Causality, VariableTable};

/// Which interfaces an FMU offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Interfaces {
    /// Model Exchange: the importer integrates the states.
    pub model_exchange: bool,
    /// Co-Simulation: the FMU integrates with its own solver.
    pub co_simulation: bool,
}

/// What the description needs besides the variables.
#[derive(Debug, Clone)]
pub struct Header<'a> {
    /// `modelName`.
    pub model_name: &'a str,
    /// `description`.
    pub description: &'a str,
    /// `modelIdentifier`: the shared library's base name.
    pub identifier: &'a str,
    /// `guid`.
    pub guid: &'a str,
    /// Default experiment stop time \[s\].
    pub stop_time: f64,
    /// Default experiment step \[s\].
    pub step: f64,
}

/// Escapes the five XML special characters for an attribute value.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// Shortest text that reads back as the same `f64`.
fn num(x: f64) -> String {
    format!("{x:?}")
}

/// The complete `modelDescription.xml`.
pub fn model_description(h: &Header<'_>, table: &VariableTable, ifaces: Interfaces) -> String {
    let mut s = String::new();
    let e = escape;
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="bondsim {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        e(h.model_name),
        e(h.guid),
        e(h.description),
        env!("CARGO_PKG_VERSION"),
    );
    if ifaces.model_exchange {
        let _ = writeln!(
            s,
            r#"  <ModelExchange modelIdentifier="{}" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#,
            e(h.identifier)
        );
    }
    if ifaces.co_simulation {
        let _ = writeln!(
            s,
            r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#,
            e(h.identifier)
        );
    }
    let mut units: Vec<&str> = table
        .vars
        .iter()
        .map(|v| v.unit.as_str())
        .filter(|u| !u.is_empty())
        .collect();
    units.sort_unstable();
    units.dedup();
    if !units.is_empty() {
        s.push_str("  <UnitDefinitions>\n");
        for u in units {
            let _ = writeln!(s, r#"    <Unit name="{}"/>"#, e(u));
        }
        s.push_str("  </UnitDefinitions>\n");
    }
    s.push_str(concat!(
        "  <TypeDefinitions>\n",
        "    <SimpleType name=\"Integrator\">\n",
        "      <Enumeration>\n",
        "        <Item name=\"rk4\" value=\"1\" description=\"classical Runge-Kutta 4, fixed step solver.step\"/>\n",
        "        <Item name=\"dopri5\" value=\"2\" description=\"adaptive Dormand-Prince 5(4), tolerances solver.rtol and solver.atol\"/>\n",
        "      </Enumeration>\n",
        "    </SimpleType>\n",
    ));
    if table
        .vars
        .iter()
        .any(|v| v.enumeration == Some(crate::variables::YAW_CONTROL_TYPE))
    {
        s.push_str(concat!(
            "    <SimpleType name=\"YawControl\">\n",
            "      <Enumeration>\n",
            "        <Item name=\"none\" value=\"1\" description=\"no built-in controller: the importer drives every input\"/>\n",
            "        <Item name=\"steer\" value=\"2\" description=\"PI yaw-rate control through steer_motor_current (the paper's steering controller)\"/>\n",
            "        <Item name=\"brake\" value=\"3\" description=\"PI yaw-rate control through brake_current_fl..rr with the slip limiter (the paper's brake controller)\"/>\n",
            "      </Enumeration>\n",
            "    </SimpleType>\n",
        ));
    }
    s.push_str(concat!(
        "  </TypeDefinitions>\n",
        "  <LogCategories>\n",
        "    <Category name=\"logStatusError\" description=\"why a call returned fmi2Error\"/>\n",
        "    <Category name=\"logStatusWarning\" description=\"a vehicle parameter outside its plausible range (the results may be outside the model's validity), logged at fmi2Instantiate and when a call compiles changed parameters\"/>\n",
        "    <Category name=\"logAll\" description=\"every message\"/>\n",
        "  </LogCategories>\n",
    ));
    let _ = writeln!(
        s,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        num(h.stop_time),
        num(h.step)
    );
    s.push_str("  <ModelVariables>\n");
    for (vr, v) in table.vars.iter().enumerate() {
        let _ = write!(
            s,
            r#"    <ScalarVariable name="{}" valueReference="{vr}" description="{}" causality="{}" variability="{}""#,
            e(&v.name),
            e(&v.description),
            v.causality.as_str(),
            v.variability,
        );
        if let Some(i) = v.initial {
            let _ = write!(s, r#" initial="{i}""#);
        }
        s.push_str(">\n");
        if let Some(ty) = v.enumeration {
            let _ = write!(s, r#"      <Enumeration declaredType="{ty}""#);
            if let Some(x) = v.start {
                let _ = write!(s, r#" start="{}""#, x as i64);
            }
        } else {
            s.push_str("      <Real");
            if !v.unit.is_empty() {
                let _ = write!(s, r#" unit="{}""#, e(&v.unit));
            }
            if let Some(d) = v.derivative_of {
                let _ = write!(s, r#" derivative="{d}""#);
            }
            if let Some(x) = v.start {
                let _ = write!(s, r#" start="{}""#, num(x));
            }
        }
        s.push_str("/>\n    </ScalarVariable>\n");
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let index = |pred: &dyn Fn(&crate::variables::Variable) -> bool| -> Vec<usize> {
        table
            .vars
            .iter()
            .enumerate()
            .filter(|(_, v)| pred(v))
            .map(|(i, _)| i + 1)
            .collect()
    };
    let outputs = index(&|v| v.causality == Causality::Output);
    let derivatives = index(&|v| v.derivative_of.is_some());
    let mut initial = index(&|v| {
        v.initial == Some("calculated")
            && (v.causality == Causality::Output
                || v.derivative_of.is_some()
                || matches!(v.role, crate::variables::Role::State(_)))
    });
    initial.sort_unstable();
    for (tag, list) in [
        ("Outputs", &outputs),
        ("Derivatives", &derivatives),
        ("InitialUnknowns", &initial),
    ] {
        if list.is_empty() {
            continue;
        }
        let _ = writeln!(s, "    <{tag}>");
        for i in list.iter() {
            let _ = writeln!(s, r#"      <Unknown index="{i}"/>"#);
        }
        let _ = writeln!(s, "    </{tag}>");
    }
    s.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    s
}
