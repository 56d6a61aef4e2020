//! Reading a plan from TOML, key by key, so that every error names its field with array
//! indices (`train[2].face`) and unknown keys are refused where they stand.

use super::format::{
    LoopCheck, Overrides, PlanError, PlanTarget, Start, TargetGenes, TrainSegment, TrainingPlan,
};

/// One table of the document and its dotted path.
struct Fields<'a> {
    path: String,
    table: &'a toml::Table,
}

impl<'a> Fields<'a> {
    fn field(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    fn only(&self, known: &[&str]) -> Result<(), PlanError> {
        match self.table.keys().find(|k| !known.contains(&k.as_str())) {
            Some(k) => Err(PlanError::new(
                self.field(k),
                format!("is not a known key (known here: {})", known.join(", ")),
            )),
            None => Ok(()),
        }
    }

    fn wrong(&self, key: &str, want: &str, got: &toml::Value) -> PlanError {
        PlanError::new(
            self.field(key),
            format!("must be {want}, got {}", describe(got)),
        )
    }

    fn string(&self, key: &str) -> Result<Option<String>, PlanError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(self.wrong(key, "a string", v)),
        }
    }

    fn required_string(&self, key: &str) -> Result<String, PlanError> {
        self.string(key)?
            .ok_or_else(|| PlanError::new(self.field(key), "is missing"))
    }

    fn count(&self, key: &str) -> Result<Option<usize>, PlanError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(toml::Value::Integer(n)) if *n >= 0 => Ok(Some(*n as usize)),
            Some(v) => Err(self.wrong(key, "a whole number >= 0", v)),
        }
    }

    fn number(&self, key: &str) -> Result<Option<f64>, PlanError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(toml::Value::Float(x)) => Ok(Some(*x)),
            Some(toml::Value::Integer(n)) => Ok(Some(*n as f64)),
            Some(v) => Err(self.wrong(key, "a number", v)),
        }
    }

    fn pair(&self, key: &str) -> Result<Option<[f64; 2]>, PlanError> {
        let Some(v) = self.table.get(key) else {
            return Ok(None);
        };
        let numbers = match v {
            toml::Value::Array(items) if items.len() == 2 => items
                .iter()
                .map(|x| match x {
                    toml::Value::Float(x) => Some(*x),
                    toml::Value::Integer(n) => Some(*n as f64),
                    _ => None,
                })
                .collect::<Option<Vec<f64>>>(),
            _ => None,
        };
        match numbers {
            Some(n) => Ok(Some([n[0], n[1]])),
            None => Err(self.wrong(key, "two numbers (one per channel)", v)),
        }
    }

    fn strings(&self, key: &str) -> Result<Option<Vec<String>>, PlanError> {
        let Some(v) = self.table.get(key) else {
            return Ok(None);
        };
        match v {
            toml::Value::Array(items) => items
                .iter()
                .map(|x| x.as_str().map(str::to_string))
                .collect::<Option<Vec<_>>>()
                .map(Some)
                .ok_or_else(|| self.wrong(key, "a list of names", v)),
            _ => Err(self.wrong(key, "a list of names", v)),
        }
    }

    fn tables(&self, key: &str) -> Result<Vec<Fields<'a>>, PlanError> {
        match self.table.get(key) {
            None => Ok(Vec::new()),
            Some(toml::Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, item)| match item {
                    toml::Value::Table(table) => Ok(Fields {
                        path: format!("{}[{i}]", self.field(key)),
                        table,
                    }),
                    other => Err(PlanError::new(
                        format!("{}[{i}]", self.field(key)),
                        format!("must be a table, got {}", describe(other)),
                    )),
                })
                .collect(),
            Some(v) => Err(self.wrong(key, &format!("an array of tables ([[{key}]])"), v)),
        }
    }

    fn start(&self) -> Result<Start, PlanError> {
        let face = self.count("face")?;
        let after = self.string("after")?;
        match (face, after) {
            (Some(_), Some(_)) => Err(PlanError::new(
                self.field("after"),
                "and `face` are both given: a start is one or the other",
            )),
            (_, Some(segment)) => Ok(Start::After { segment }),
            (Some(f), None) => match u8::try_from(f) {
                Ok(face) => Ok(Start::Rest { face: Some(face) }),
                Err(_) => Err(PlanError::new(
                    self.field("face"),
                    format!("must be a face label in 1..=20, got {f}"),
                )),
            },
            (None, None) => Ok(Start::Rest { face: None }),
        }
    }

    fn overrides(&self) -> Result<Overrides, PlanError> {
        Ok(Overrides {
            k_pas: self.number("k_pas")?,
            k_act: self.number("k_act")?,
            gravity: self.number("gravity")?,
            friction: self.number("friction")?,
            command_offset: self.pair("command_offset")?,
        })
    }
}

fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("the text {s}"),
        toml::Value::Integer(n) => format!("the whole number {n}"),
        toml::Value::Float(x) => format!("the number {x}"),
        toml::Value::Boolean(b) => format!("{b}"),
        toml::Value::Datetime(d) => format!("the date {d}"),
        toml::Value::Array(a) => format!("a list of {}", a.len()),
        toml::Value::Table(_) => "a table".into(),
    }
}

const OVERRIDE_KEYS: [&str; 5] = ["k_pas", "k_act", "gravity", "friction", "command_offset"];

impl TrainingPlan {
    /// Parses and validates a plan from TOML (the format of `plans/*.toml`).
    pub fn from_toml_str(text: &str) -> Result<TrainingPlan, PlanError> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            PlanError::new("plan", format!("is not valid TOML: {}", e.message().trim()))
        })?;
        let top = Fields {
            path: String::new(),
            table: &table,
        };
        top.only(&["version", "locomotion", "targets", "train", "closed_loop"])?;
        let version = top
            .count("version")?
            .ok_or_else(|| PlanError::new("version", "is missing (this release reads 1)"))?;
        let targets = top
            .tables("targets")?
            .iter()
            .map(|t| {
                t.only(&["name", "a", "omega", "phi", "b"])?;
                let name = t.required_string("name")?;
                let kinds = [t.pair("a")?, t.pair("omega")?, t.pair("phi")?, t.pair("b")?];
                let given = kinds.iter().filter(|k| k.is_some()).count();
                let fixed = match kinds {
                    [Some(a), Some(omega), Some(phi), Some(b)] => {
                        Some(TargetGenes { a, omega, phi, b })
                    }
                    [None, None, None, None] => None,
                    _ => {
                        let missing = ["a", "omega", "phi", "b"]
                            .iter()
                            .zip(&kinds)
                            .find(|(_, k)| k.is_none())
                            .map(|(name, _)| *name)
                            .unwrap_or("a");
                        return Err(PlanError::new(
                            t.field(missing),
                            format!(
                                "is missing: a fixed target gives all of a, omega, phi and b \
                                 ({given} of 4 given), a free one none"
                            ),
                        ));
                    }
                };
                Ok(PlanTarget { name, fixed })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut train_keys = vec!["name", "target", "face", "after", "steps", "washout"];
        train_keys.extend(OVERRIDE_KEYS);
        let train = top
            .tables("train")?
            .iter()
            .map(|s| {
                s.only(&train_keys)?;
                Ok(TrainSegment {
                    name: s.required_string("name")?,
                    target: s.required_string("target")?,
                    start: s.start()?,
                    overrides: s.overrides()?,
                    steps: s.count("steps")?,
                    washout: s.count("washout")?.unwrap_or(0),
                })
            })
            .collect::<Result<Vec<_>, PlanError>>()?;
        let mut check_keys = vec!["name", "face", "after", "expect", "steps"];
        check_keys.extend(OVERRIDE_KEYS);
        let closed_loop = top
            .tables("closed_loop")?
            .iter()
            .map(|c| {
                c.only(&check_keys)?;
                Ok(LoopCheck {
                    name: c.required_string("name")?,
                    start: c.start()?,
                    overrides: c.overrides()?,
                    expect: c.string("expect")?,
                    steps: c.count("steps")?,
                })
            })
            .collect::<Result<Vec<_>, PlanError>>()?;
        let plan = TrainingPlan {
            version: u32::try_from(version).unwrap_or(u32::MAX),
            targets,
            locomotion: top.strings("locomotion")?,
            train,
            closed_loop,
        };
        plan.validate()?;
        Ok(plan)
    }

    /// The plan as TOML, in the form [`TrainingPlan::from_toml_str`] reads (a round trip).
    pub fn to_toml_string(&self) -> String {
        use std::fmt::Write;
        let mut out = format!("version = {}\n", self.version);
        if let Some(names) = &self.locomotion {
            let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
            let _ = writeln!(out, "locomotion = [{}]", quoted.join(", "));
        }
        let start = |out: &mut String, start: &Start| match start {
            Start::Rest { face: Some(f) } => {
                let _ = writeln!(out, "face = {f}");
            }
            Start::Rest { face: None } => {}
            Start::After { segment } => {
                let _ = writeln!(out, "after = {segment:?}");
            }
        };
        let overrides = |out: &mut String, o: &Overrides| {
            for (key, value) in [
                ("k_pas", o.k_pas),
                ("k_act", o.k_act),
                ("gravity", o.gravity),
                ("friction", o.friction),
            ] {
                if let Some(x) = value {
                    let _ = writeln!(out, "{key} = {x:?}");
                }
            }
            if let Some(c) = o.command_offset {
                let _ = writeln!(out, "command_offset = [{:?}, {:?}]", c[0], c[1]);
            }
        };
        for t in &self.targets {
            let _ = write!(out, "\n[[targets]]\nname = {:?}\n", t.name);
            if let Some(g) = &t.fixed {
                for (key, v) in [("a", g.a), ("omega", g.omega), ("phi", g.phi), ("b", g.b)] {
                    let _ = writeln!(out, "{key} = [{:?}, {:?}]", v[0], v[1]);
                }
            }
        }
        for s in &self.train {
            let _ = write!(
                out,
                "\n[[train]]\nname = {:?}\ntarget = {:?}\n",
                s.name, s.target
            );
            start(&mut out, &s.start);
            overrides(&mut out, &s.overrides);
            if let Some(n) = s.steps {
                let _ = writeln!(out, "steps = {n}");
            }
            if s.washout > 0 {
                let _ = writeln!(out, "washout = {}", s.washout);
            }
        }
        for c in &self.closed_loop {
            let _ = write!(out, "\n[[closed_loop]]\nname = {:?}\n", c.name);
            start(&mut out, &c.start);
            overrides(&mut out, &c.overrides);
            if let Some(e) = &c.expect {
                let _ = writeln!(out, "expect = {e:?}");
            }
            if let Some(n) = c.steps {
                let _ = writeln!(out, "steps = {n}");
            }
        }
        out
    }
}
