//! Initial regulator fields (the spec's `uniform_field`, `gaussian_cap`,
//! `equatorial_ring`, `noisy_field`, `from_function`), evaluated on vertex
//! positions in simulation units. Every generator returns one value ≥ 0 per
//! vertex (negative values are clipped to 0: `c` is a density).

use dynmesh_mesh::vec3::{dot, norm, scale, sub};

use crate::LabError;

/// A recipe for a per-vertex field.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldSpec {
    /// The same value everywhere.
    Uniform { value: f64 },
    /// `background + amplitude · exp(−|x − center|² / 2 width²)`.
    GaussianCap { center: [f64; 3], width: f64, amplitude: f64, background: f64 },
    /// `background + amplitude · exp(−(x·â − offset)² / 2 width²)`, a band
    /// around the plane normal to `axis` at signed distance `offset` from the
    /// origin (the centre of a prepared mesh).
    EquatorialRing { axis: [f64; 3], width: f64, amplitude: f64, background: f64, offset: f64 },
    /// `mean + std · N(0, 1)`, clipped at 0, from a seeded generator.
    Noisy { mean: f64, std: f64, seed: u64 },
    /// An expression in `x`, `y`, `z` (and `r = |x|`), see [`Expr`].
    Expression(String),
}

impl FieldSpec {
    /// Evaluates the field on `points`.
    pub fn evaluate(&self, points: &[[f64; 3]]) -> Result<Vec<f64>, LabError> {
        let clip = |v: f64| if v.is_finite() { v.max(0.0) } else { f64::NAN };
        let out: Vec<f64> = match self {
            FieldSpec::Uniform { value } => points.iter().map(|_| clip(*value)).collect(),
            FieldSpec::GaussianCap { center, width, amplitude, background } => {
                positive("width", *width)?;
                points
                    .iter()
                    .map(|p| {
                        let d = sub(*p, *center);
                        clip(background + amplitude * (-dot(d, d) / (2.0 * width * width)).exp())
                    })
                    .collect()
            }
            FieldSpec::EquatorialRing { axis, width, amplitude, background, offset } => {
                positive("width", *width)?;
                let l = norm(*axis);
                if !(l > 0.0) {
                    return Err(LabError::InvalidParameter { field: "axis".into(), message: "must be a non-zero vector".into() });
                }
                let a = scale(*axis, 1.0 / l);
                points
                    .iter()
                    .map(|p| {
                        let h = dot(*p, a) - offset;
                        clip(background + amplitude * (-h * h / (2.0 * width * width)).exp())
                    })
                    .collect()
            }
            FieldSpec::Noisy { mean, std, seed } => {
                let mut rng = SplitMix::new(*seed);
                points.iter().map(|_| clip(mean + std * rng.normal())).collect()
            }
            FieldSpec::Expression(src) => {
                let e = Expr::parse(src)?;
                points.iter().map(|p| clip(e.eval(*p))).collect()
            }
        };
        if let Some(i) = out.iter().position(|v| !v.is_finite()) {
            return Err(LabError::InvalidParameter {
                field: "initial field".into(),
                message: format!("not finite at vertex {i} ({:?})", points[i]),
            });
        }
        Ok(out)
    }
}

fn positive(field: &str, v: f64) -> Result<(), LabError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(LabError::InvalidParameter { field: field.into(), message: format!("must be > 0, got {v}") })
    }
}

/// SplitMix64 with a Box–Muller normal: deterministic across platforms.
#[derive(Debug, Clone)]
pub struct SplitMix(u64);

impl SplitMix {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// A parsed arithmetic expression in `x`, `y`, `z`, `r`.
///
/// Grammar: numbers, the variables `x y z r`, the constants `pi e`,
/// `+ − * / ^` (`^` right-associative, binding tighter than unary minus),
/// parentheses, and the functions `sin cos tan exp log sqrt abs tanh`
/// (one argument), `min max pow atan2` (two).
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    Num(f64),
    Var(usize),
    Radius,
    Neg(Box<Expr>),
    Bin(char, Box<Expr>, Box<Expr>),
    Call(&'static str, Vec<Expr>),
}

const UNARY: [&str; 8] = ["sin", "cos", "tan", "exp", "log", "sqrt", "abs", "tanh"];
const BINARY: [&str; 4] = ["min", "max", "pow", "atan2"];

impl Expr {
    /// Parses `src`; errors give the character position.
    pub fn parse(src: &str) -> Result<Expr, LabError> {
        let mut p = Parser { s: src.as_bytes(), i: 0, src };
        let e = p.sum()?;
        p.ws();
        if p.i < p.s.len() {
            return Err(p.err("unexpected character"));
        }
        Ok(e)
    }

    /// Evaluates at a point.
    pub fn eval(&self, p: [f64; 3]) -> f64 {
        match self {
            Expr::Num(v) => *v,
            Expr::Var(k) => p[*k],
            Expr::Radius => norm(p),
            Expr::Neg(a) => -a.eval(p),
            Expr::Bin(op, a, b) => {
                let (a, b) = (a.eval(p), b.eval(p));
                match op {
                    '+' => a + b,
                    '-' => a - b,
                    '*' => a * b,
                    '/' => a / b,
                    _ => a.powf(b),
                }
            }
            Expr::Call(name, args) => {
                let a = args[0].eval(p);
                let b = args.get(1).map(|e| e.eval(p)).unwrap_or(0.0);
                match *name {
                    "sin" => a.sin(),
                    "cos" => a.cos(),
                    "tan" => a.tan(),
                    "exp" => a.exp(),
                    "log" => a.ln(),
                    "sqrt" => a.sqrt(),
                    "abs" => a.abs(),
                    "tanh" => a.tanh(),
                    "min" => a.min(b),
                    "max" => a.max(b),
                    "pow" => a.powf(b),
                    _ => a.atan2(b),
                }
            }
        }
    }
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
    src: &'a str,
}

impl Parser<'_> {
    fn err(&self, what: &str) -> LabError {
        LabError::InvalidParameter {
            field: "expression".into(),
            message: format!("{what} at position {} in '{}'", self.i + 1, self.src),
        }
    }
    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }
    fn eat(&mut self, c: u8) -> bool {
        self.ws();
        if self.i < self.s.len() && self.s[self.i] == c {
            self.i += 1;
            true
        } else {
            false
        }
    }
    fn sum(&mut self) -> Result<Expr, LabError> {
        let mut e = self.product()?;
        loop {
            if self.eat(b'+') {
                e = Expr::Bin('+', Box::new(e), Box::new(self.product()?));
            } else if self.eat(b'-') {
                e = Expr::Bin('-', Box::new(e), Box::new(self.product()?));
            } else {
                return Ok(e);
            }
        }
    }
    fn product(&mut self) -> Result<Expr, LabError> {
        let mut e = self.unary()?;
        loop {
            if self.eat(b'*') {
                e = Expr::Bin('*', Box::new(e), Box::new(self.unary()?));
            } else if self.eat(b'/') {
                e = Expr::Bin('/', Box::new(e), Box::new(self.unary()?));
            } else {
                return Ok(e);
            }
        }
    }
    fn unary(&mut self) -> Result<Expr, LabError> {
        if self.eat(b'-') {
            return Ok(Expr::Neg(Box::new(self.unary()?)));
        }
        if self.eat(b'+') {
            return self.unary();
        }
        self.power()
    }
    fn power(&mut self) -> Result<Expr, LabError> {
        let base = self.atom()?;
        if self.eat(b'^') {
            let exp = self.unary()?;
            return Ok(Expr::Bin('^', Box::new(base), Box::new(exp)));
        }
        Ok(base)
    }
    fn atom(&mut self) -> Result<Expr, LabError> {
        self.ws();
        if self.eat(b'(') {
            let e = self.sum()?;
            if !self.eat(b')') {
                return Err(self.err("missing ')'"));
            }
            return Ok(e);
        }
        let start = self.i;
        if self.i < self.s.len() && (self.s[self.i].is_ascii_digit() || self.s[self.i] == b'.') {
            while self.i < self.s.len() && (self.s[self.i].is_ascii_digit() || self.s[self.i] == b'.') {
                self.i += 1;
            }
            if self.i < self.s.len() && (self.s[self.i] == b'e' || self.s[self.i] == b'E') {
                let save = self.i;
                self.i += 1;
                if self.i < self.s.len() && (self.s[self.i] == b'+' || self.s[self.i] == b'-') {
                    self.i += 1;
                }
                if self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                    while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                        self.i += 1;
                    }
                } else {
                    self.i = save;
                }
            }
            let text = &self.src[start..self.i];
            return text.parse().map(Expr::Num).map_err(|_| {
                self.i = start;
                self.err("bad number")
            });
        }
        while self.i < self.s.len() && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'_') {
            self.i += 1;
        }
        let name = &self.src[start..self.i];
        match name {
            "" => Err(self.err("expected a number, a variable or '('")),
            "x" => Ok(Expr::Var(0)),
            "y" => Ok(Expr::Var(1)),
            "z" => Ok(Expr::Var(2)),
            "r" => Ok(Expr::Radius),
            "pi" => Ok(Expr::Num(std::f64::consts::PI)),
            "e" => Ok(Expr::Num(std::f64::consts::E)),
            _ => {
                let arity = if let Some(f) = UNARY.iter().find(|f| **f == name) {
                    (*f, 1)
                } else if let Some(f) = BINARY.iter().find(|f| **f == name) {
                    (*f, 2)
                } else {
                    self.i = start;
                    return Err(self.err(&format!("unknown name '{name}'")));
                };
                if !self.eat(b'(') {
                    return Err(self.err(&format!("'{name}' needs '('")));
                }
                let mut args = vec![self.sum()?];
                while self.eat(b',') {
                    args.push(self.sum()?);
                }
                if !self.eat(b')') {
                    return Err(self.err("missing ')'"));
                }
                if args.len() != arity.1 {
                    return Err(self.err(&format!("'{name}' takes {} argument(s), got {}", arity.1, args.len())));
                }
                Ok(Expr::Call(arity.0, args))
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn expressions_evaluate_with_precedence() {
        let p = [0.5, -2.0, 3.0];
        let cases = [
            ("1 + 2 * 3", 7.0),
            ("-2^2", -4.0),
            ("2^3^2", 512.0),
            ("(x + y) * z", -4.5),
            ("max(z, 4) - min(x, y)", 6.0),
            ("exp(0) + sqrt(16) + abs(y)", 7.0),
            ("1e-1 * 10 + r^2", 1.0 + 13.25),
            ("pi - pi", 0.0),
        ];
        for (src, want) in cases {
            let got = Expr::parse(src).unwrap().eval(p);
            assert!((got - want).abs() < 1e-12, "{src}: {got} vs {want}");
        }
    }

    #[test]
    fn expression_errors_say_where() {
        for (src, what) in [("1 +", "position 4"), ("foo(x)", "unknown name 'foo'"), ("(x", "missing ')'"), ("min(x)", "2 argument")] {
            let e = Expr::parse(src).unwrap_err().to_string();
            assert!(e.contains(what), "{src}: {e}");
        }
    }

    #[test]
    fn generators_are_bounded_and_deterministic() {
        let pts: Vec<[f64; 3]> = (0..200).map(|i| { let t = i as f64 * 0.1; [t.cos(), t.sin(), (t * 0.3).sin()] }).collect();
        let cap = FieldSpec::GaussianCap { center: [1.0, 0.0, 0.0], width: 0.3, amplitude: 2.0, background: 0.1 }
            .evaluate(&pts)
            .unwrap();
        assert!((cap[0] - 2.1).abs() < 1e-12 && cap.iter().all(|&v| (0.1..=2.1).contains(&v)));
        let ring = FieldSpec::EquatorialRing { axis: [0.0, 0.0, 2.0], width: 0.1, amplitude: 1.0, background: 0.0, offset: 0.0 }
            .evaluate(&pts)
            .unwrap();
        assert!((ring[0] - 1.0).abs() < 1e-12);
        let a = FieldSpec::Noisy { mean: 1.0, std: 0.2, seed: 7 }.evaluate(&pts).unwrap();
        let b = FieldSpec::Noisy { mean: 1.0, std: 0.2, seed: 7 }.evaluate(&pts).unwrap();
        assert_eq!(a, b);
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        assert!((mean - 1.0).abs() < 0.05, "{mean}");
        let e = FieldSpec::Expression("z - 10".into()).evaluate(&pts).unwrap();
        assert!(e.iter().all(|&v| v == 0.0), "clipped to a density ≥ 0");
        assert!(FieldSpec::Expression("log(x - 5)".into()).evaluate(&pts).is_err());
    }
}
