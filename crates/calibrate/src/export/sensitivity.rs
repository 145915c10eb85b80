//! Exported geometric sensitivities (`crate::sensitivity`): the nominal chain
//! as tables, each parameter's changed link at `+STEP` and `-STEP`, and
//! `gpcal_sensitivities(q, s)`, which fills `s[j * K + k]` with joint `j`'s
//! share of undoing a unit error of parameter `k`, as gpcal computes it.
//!
//! Uses the frame product, joint motion and tool Jacobian the torque code
//! emits (`torque_code`), so it is written after it.

use std::fmt::Write as _;

use glam::DAffine3;
use gpcal_kinematics::JointKind;
use gpcal_vm::export::Language;

use crate::features::Features;
use crate::sensitivity::{STEP, Sensitivities};

/// `[R | t]` row-major, as the exported frame product reads it.
fn affine_values(t: &DAffine3) -> [f64; 12] {
    let m = t.matrix3;
    let p = t.translation;
    [
        m.x_axis.x, m.y_axis.x, m.z_axis.x, p.x, m.x_axis.y, m.y_axis.y, m.z_axis.y, p.y,
        m.x_axis.z, m.y_axis.z, m.z_axis.z, p.z,
    ]
}

fn list(values: impl IntoIterator<Item = f64>) -> String {
    values
        .into_iter()
        .map(|v| format!("{v:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The chain and perturbation tables, one literal per row, in `open ... close`.
struct Tables {
    before: Vec<String>,
    after: Vec<String>,
    axis: Vec<String>,
    direction: String,
    offset: String,
    prismatic: Vec<bool>,
    tool: String,
    /// Per parameter: its link (`n` for the tool) and `[plus, minus]` rows.
    link: Vec<usize>,
    alt_before: Vec<[String; 2]>,
    alt_after: Vec<[String; 2]>,
    alt_offset: Vec<[f64; 2]>,
}

fn tables(features: &Features, sensitivities: &Sensitivities) -> Tables {
    let robot = &features.robot;
    let n = robot.dof();
    let splits: Vec<_> = robot.joints.iter().map(|j| j.motion_split()).collect();
    let mut t = Tables {
        before: splits.iter().map(|s| list(affine_values(&s.0))).collect(),
        after: splits.iter().map(|s| list(affine_values(&s.2))).collect(),
        axis: splits.iter().map(|s| list([s.1.x, s.1.y, s.1.z])).collect(),
        direction: list(robot.joints.iter().map(|j| j.direction)),
        offset: list(robot.joints.iter().map(|j| j.offset)),
        prismatic: robot
            .joints
            .iter()
            .map(|j| j.kind == JointKind::Prismatic)
            .collect(),
        tool: list(affine_values(&robot.tool)),
        link: Vec::new(),
        alt_before: Vec::new(),
        alt_after: Vec::new(),
        alt_offset: Vec::new(),
    };
    for (link, sides) in sensitivities.perturbations() {
        t.link.push(link.unwrap_or(n));
        t.alt_before
            .push(sides.map(|(before, _, _)| list(affine_values(&before))));
        t.alt_after
            .push(sides.map(|(_, after, _)| list(affine_values(&after))));
        t.alt_offset.push(sides.map(|(_, _, offset)| offset));
    }
    t
}

/// `gpcal_sensitivities` and its tables in `language` (empty without sensitivities).
pub fn sensitivity_code(features: &Features, language: Language) -> String {
    let Some(sensitivities) = &features.sensitivities else {
        return String::new();
    };
    let n = features.dof;
    let k = sensitivities.len();
    let t = tables(features, sensitivities);
    let scale = 0.5 / STEP;
    let mut s = String::new();
    match language {
        Language::C => {
            let rows = |v: &[String]| {
                v.iter()
                    .map(|r| format!("{{{r}}}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let pairs = |v: &[[String; 2]]| {
                v.iter()
                    .map(|[a, b]| format!("{{{{{a}}}, {{{b}}}}}"))
                    .collect::<Vec<_>>()
                    .join(",\n    ")
            };
            let _ = writeln!(
                s,
                "static const double GP_BEFORE[{n}][12] = {{{}}};\nstatic const double GP_AFTER[{n}][12] = {{{}}};\nstatic const double GP_AXIS[{n}][3] = {{{}}};\nstatic const double GP_DIRECTION[{n}] = {{{}}};\nstatic const double GP_OFFSET[{n}] = {{{}}};\nstatic const int GP_PRISMATIC[{n}] = {{{}}};\nstatic const double GP_TOOL[12] = {{{}}};",
                rows(&t.before),
                rows(&t.after),
                rows(&t.axis),
                t.direction,
                t.offset,
                t.prismatic
                    .iter()
                    .map(|p| if *p { "1" } else { "0" })
                    .collect::<Vec<_>>()
                    .join(", "),
                t.tool
            );
            let _ = writeln!(
                s,
                "/* Per geometric parameter: the link it changes ({n}: the tool) and that link at +/-{STEP:?}. */\nstatic const int GP_SENS_LINK[{k}] = {{{}}};\nstatic const double GP_SENS_BEFORE[{k}][2][12] = {{\n    {}}};\nstatic const double GP_SENS_AFTER[{k}][2][12] = {{\n    {}}};\nstatic const double GP_SENS_OFFSET[{k}][2] = {{{}}};\n",
                t.link
                    .iter()
                    .map(|l| l.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                pairs(&t.alt_before),
                pairs(&t.alt_after),
                t.alt_offset
                    .iter()
                    .map(|[a, b]| format!("{{{a:?}, {b:?}}}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            let _ = writeln!(
                s,
                "/* Tool point with parameter p's link at side (0: +step, 1: -step). */
static void gp_sens_tip(const double *q, int p, int side, double *tip) {{
    double t[12] = {{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0}}, m[12], tmp[12];
    int link = GP_SENS_LINK[p];
    for (int i = 0; i < {n}; i++) {{
        int alt = i == link;
        gp_frame_mul(t, alt ? GP_SENS_BEFORE[p][side] : GP_BEFORE[i], tmp); memcpy(t, tmp, sizeof tmp);
        gp_motion(GP_AXIS[i][0], GP_AXIS[i][1], GP_AXIS[i][2], GP_DIRECTION[i] * q[i] + (alt ? GP_SENS_OFFSET[p][side] : GP_OFFSET[i]), GP_PRISMATIC[i], m);
        gp_frame_mul(t, m, tmp); memcpy(t, tmp, sizeof tmp);
        gp_frame_mul(t, alt ? GP_SENS_AFTER[p][side] : GP_AFTER[i], tmp); memcpy(t, tmp, sizeof tmp);
    }}
    gp_frame_mul(t, link == {n} ? GP_SENS_BEFORE[p][side] : GP_TOOL, tmp);
    tip[0] = tmp[3]; tip[1] = tmp[7]; tip[2] = tmp[11];
}}

/* s[j * {k} + p]: joint j's share of undoing a unit error of parameter p (zeros near a singularity). */
void gpcal_sensitivities(const double *q, double *s) {{
    double jp[{jp}], a[3][3], inv[3][3];
    gpcal_tool_jacobian(q, jp);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {{
            a[r][c] = 0.0;
            for (int j = 0; j < {n}; j++) a[r][c] += jp[r * {n} + j] * jp[c * {n} + j];
        }}
    double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    for (int i = 0; i < {nk}; i++) s[i] = 0.0;
    if (!(fabs(det) > 1e-18)) return;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            inv[r][c] = (a[(c + 1) % 3][(r + 1) % 3] * a[(c + 2) % 3][(r + 2) % 3] - a[(c + 1) % 3][(r + 2) % 3] * a[(c + 2) % 3][(r + 1) % 3]) / det;
    for (int p = 0; p < {k}; p++) {{
        double plus[3], minus[3], d[3], y[3];
        gp_sens_tip(q, p, 0, plus);
        gp_sens_tip(q, p, 1, minus);
        for (int r = 0; r < 3; r++) d[r] = (plus[r] - minus[r]) * {scale:?};
        for (int r = 0; r < 3; r++) y[r] = inv[r][0] * d[0] + inv[r][1] * d[1] + inv[r][2] * d[2];
        for (int j = 0; j < {n}; j++) s[j * {k} + p] = jp[j] * y[0] + jp[{n} + j] * y[1] + jp[{n2} + j] * y[2];
    }}
}}
",
                jp = 3 * n,
                nk = n * k,
                n2 = 2 * n,
            );
        }
        Language::Rust => {
            let rows = |v: &[String]| {
                v.iter()
                    .map(|r| format!("[{r}]"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let pairs = |v: &[[String; 2]]| {
                v.iter()
                    .map(|[a, b]| format!("[[{a}], [{b}]]"))
                    .collect::<Vec<_>>()
                    .join(",\n    ")
            };
            let _ = writeln!(
                s,
                "const GP_BEFORE: [[f64; 12]; {n}] = [{}];\nconst GP_AFTER: [[f64; 12]; {n}] = [{}];\nconst GP_AXIS: [[f64; 3]; {n}] = [{}];\nconst GP_DIRECTION: [f64; {n}] = [{}];\nconst GP_OFFSET: [f64; {n}] = [{}];\nconst GP_PRISMATIC: [bool; {n}] = [{}];\nconst GP_TOOL: [f64; 12] = [{}];",
                rows(&t.before),
                rows(&t.after),
                rows(&t.axis),
                t.direction,
                t.offset,
                t.prismatic
                    .iter()
                    .map(|p| p.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                t.tool
            );
            let _ = writeln!(
                s,
                "/// Per geometric parameter: the link it changes ({n}: the tool) and that link at +/-{STEP:?}.\nconst GP_SENS_LINK: [usize; {k}] = [{}];\nconst GP_SENS_BEFORE: [[[f64; 12]; 2]; {k}] = [\n    {}];\nconst GP_SENS_AFTER: [[[f64; 12]; 2]; {k}] = [\n    {}];\nconst GP_SENS_OFFSET: [[f64; 2]; {k}] = [{}];\n",
                t.link
                    .iter()
                    .map(|l| l.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                pairs(&t.alt_before),
                pairs(&t.alt_after),
                t.alt_offset
                    .iter()
                    .map(|[a, b]| format!("[{a:?}, {b:?}]"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            let _ = writeln!(
                s,
                "/// Tool point with parameter p's link at side (0: +step, 1: -step).
fn gp_sens_tip(q: &[f64], p: usize, side: usize) -> [f64; 3] {{
    let mut t: [f64; 12] = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let link = GP_SENS_LINK[p];
    for i in 0..{n} {{
        let alt = i == link;
        t = frame_mul(&t, if alt {{ &GP_SENS_BEFORE[p][side] }} else {{ &GP_BEFORE[i] }});
        let offset = if alt {{ GP_SENS_OFFSET[p][side] }} else {{ GP_OFFSET[i] }};
        t = frame_mul(&t, &motion(GP_AXIS[i][0], GP_AXIS[i][1], GP_AXIS[i][2], GP_DIRECTION[i] * q[i] + offset, GP_PRISMATIC[i]));
        t = frame_mul(&t, if alt {{ &GP_SENS_AFTER[p][side] }} else {{ &GP_AFTER[i] }});
    }}
    let t = frame_mul(&t, if link == {n} {{ &GP_SENS_BEFORE[p][side] }} else {{ &GP_TOOL }});
    [t[3], t[7], t[11]]
}}

/// `s[j * {k} + p]`: joint j's share of undoing a unit error of parameter p (zeros near a singularity).
#[allow(clippy::all)]
pub fn gpcal_sensitivities(q: &[f64]) -> Vec<f64> {{
    let jp = gpcal_tool_jacobian(q);
    let mut a = [[0.0f64; 3]; 3];
    for r in 0..3 {{
        for c in 0..3 {{
            for j in 0..{n} {{
                a[r][c] += jp[r * {n} + j] * jp[c * {n} + j];
            }}
        }}
    }}
    let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    let mut s = vec![0.0; {nk}];
    if !(det.abs() > 1e-18) {{
        return s;
    }}
    let mut inv = [[0.0f64; 3]; 3];
    for r in 0..3 {{
        for c in 0..3 {{
            inv[r][c] = (a[(c + 1) % 3][(r + 1) % 3] * a[(c + 2) % 3][(r + 2) % 3] - a[(c + 1) % 3][(r + 2) % 3] * a[(c + 2) % 3][(r + 1) % 3]) / det;
        }}
    }}
    for p in 0..{k} {{
        let (plus, minus) = (gp_sens_tip(q, p, 0), gp_sens_tip(q, p, 1));
        let d: Vec<f64> = (0..3).map(|r| (plus[r] - minus[r]) * {scale:?}).collect();
        let y: Vec<f64> = (0..3).map(|r| inv[r][0] * d[0] + inv[r][1] * d[1] + inv[r][2] * d[2]).collect();
        for j in 0..{n} {{
            s[j * {k} + p] = jp[j] * y[0] + jp[{n} + j] * y[1] + jp[{n2} + j] * y[2];
        }}
    }}
    s
}}
",
                nk = n * k,
                n2 = 2 * n,
            );
        }
        _ => {
            let rows = |v: &[String]| {
                v.iter()
                    .map(|r| format!("[{r}]"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let pairs = |v: &[[String; 2]]| {
                v.iter()
                    .map(|[a, b]| format!("[[{a}], [{b}]]"))
                    .collect::<Vec<_>>()
                    .join(",\n    ")
            };
            let _ = writeln!(
                s,
                "GP_BEFORE = [{}]\nGP_AFTER = [{}]\nGP_AXIS = [{}]\nGP_DIRECTION = [{}]\nGP_OFFSET = [{}]\nGP_PRISMATIC = [{}]\nGP_TOOL = [{}]",
                rows(&t.before),
                rows(&t.after),
                rows(&t.axis),
                t.direction,
                t.offset,
                t.prismatic
                    .iter()
                    .map(|p| if *p { "True" } else { "False" })
                    .collect::<Vec<_>>()
                    .join(", "),
                t.tool
            );
            let _ = writeln!(
                s,
                "# Per geometric parameter: the link it changes ({n}: the tool) and that link at +/-{STEP:?}.\nGP_SENS_LINK = [{}]\nGP_SENS_BEFORE = [\n    {}]\nGP_SENS_AFTER = [\n    {}]\nGP_SENS_OFFSET = [{}]\n",
                t.link
                    .iter()
                    .map(|l| l.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                pairs(&t.alt_before),
                pairs(&t.alt_after),
                t.alt_offset
                    .iter()
                    .map(|[a, b]| format!("[{a:?}, {b:?}]"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            let _ = writeln!(
                s,
                "def gp_sens_tip(q, p, side):
    \"\"\"Tool point with parameter p's link at side (0: +step, 1: -step).\"\"\"
    t = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    link = GP_SENS_LINK[p]
    for i in range({n}):
        alt = i == link
        t = frame_mul(t, GP_SENS_BEFORE[p][side] if alt else GP_BEFORE[i])
        offset = GP_SENS_OFFSET[p][side] if alt else GP_OFFSET[i]
        t = frame_mul(t, motion(GP_AXIS[i][0], GP_AXIS[i][1], GP_AXIS[i][2], GP_DIRECTION[i] * q[i] + offset, GP_PRISMATIC[i]))
        t = frame_mul(t, GP_SENS_AFTER[p][side] if alt else GP_AFTER[i])
    t = frame_mul(t, GP_SENS_BEFORE[p][side] if link == {n} else GP_TOOL)
    return [t[3], t[7], t[11]]


def gpcal_sensitivities(q):
    \"\"\"s[j][p]: joint j's share of undoing a unit error of parameter p (zeros near a singularity).\"\"\"
    jp = gpcal_tool_jacobian(q)
    a = [[sum(jp[r * {n} + j] * jp[c * {n} + j] for j in range({n})) for c in range(3)] for r in range(3)]
    det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    s = [[0.0] * {k} for _ in range({n})]
    if not abs(det) > 1e-18:
        return s
    inv = [[(a[(c + 1) % 3][(r + 1) % 3] * a[(c + 2) % 3][(r + 2) % 3] - a[(c + 1) % 3][(r + 2) % 3] * a[(c + 2) % 3][(r + 1) % 3]) / det for c in range(3)] for r in range(3)]
    for p in range({k}):
        plus, minus = gp_sens_tip(q, p, 0), gp_sens_tip(q, p, 1)
        d = [(plus[r] - minus[r]) * {scale:?} for r in range(3)]
        y = [inv[r][0] * d[0] + inv[r][1] * d[1] + inv[r][2] * d[2] for r in range(3)]
        for j in range({n}):
            s[j][p] = jp[j] * y[0] + jp[{n} + j] * y[1] + jp[{n2} + j] * y[2]
    return s

",
                n2 = 2 * n,
            );
        }
    }
    s
}
