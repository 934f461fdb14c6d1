//! A small command-line reader: flags in any order, each taken once.

use anyhow::{bail, Context};

/// The arguments after the command.
pub struct Flags {
    args: Vec<Option<String>>,
}

impl Flags {
    /// Hold `args` for the command to take.
    pub fn parse(args: Vec<String>) -> anyhow::Result<Flags> {
        Ok(Flags {
            args: args.into_iter().map(Some).collect(),
        })
    }

    /// The first argument that is not a flag.
    pub fn positional(&mut self, what: &str) -> anyhow::Result<String> {
        let mut k = 0;
        while k < self.args.len() {
            match self.args[k].as_deref() {
                Some(a) if a.starts_with('-') => k += if takes_value(a) { 2 } else { 1 },
                Some(_) => return Ok(self.args[k].take().unwrap_or_default()),
                None => k += 1,
            }
        }
        bail!("{what} is missing")
    }

    /// Every value of a flag that may be repeated.
    pub fn values(&mut self, flag: &str) -> anyhow::Result<Vec<String>> {
        let mut found = Vec::new();
        let mut k = 0;
        while k < self.args.len() {
            if self.args[k].as_deref() == Some(flag) {
                self.args[k] = None;
                let v = self.args.get_mut(k + 1).and_then(Option::take);
                found.push(v.with_context(|| format!("{flag} needs a value"))?);
            }
            k += 1;
        }
        Ok(found)
    }

    /// The value of a flag given at most once.
    pub fn value(&mut self, flag: &str) -> anyhow::Result<Option<String>> {
        let mut all = self.values(flag)?;
        if all.len() > 1 {
            bail!("{flag} is given {} times", all.len());
        }
        Ok(all.pop())
    }

    /// A numeric flag's value.
    pub fn number<T: std::str::FromStr>(&mut self, flag: &str) -> anyhow::Result<Option<T>> {
        match self.value(flag)? {
            None => Ok(None),
            Some(v) => v
                .parse()
                .map(Some)
                .map_err(|_| anyhow::anyhow!("{flag}: cannot parse {v:?}")),
        }
    }

    /// Whether a flag without a value is there.
    pub fn switch(&mut self, flag: &str) -> bool {
        let mut seen = false;
        for a in &mut self.args {
            if a.as_deref() == Some(flag) {
                *a = None;
                seen = true;
            }
        }
        seen
    }

    /// Refuse whatever was not taken.
    pub fn finish(self) -> anyhow::Result<()> {
        let left: Vec<String> = self.args.into_iter().flatten().collect();
        if !left.is_empty() {
            bail!("unknown arguments {left:?} (simx-sweep --help)");
        }
        Ok(())
    }
}

/// Flags followed by a value (for finding the positional argument).
fn takes_value(flag: &str) -> bool {
    !matches!(
        flag,
        "--keep-outputs" | "--replace-sweep" | "--quiet" | "--partial" | "--no-baseline"
    )
}
