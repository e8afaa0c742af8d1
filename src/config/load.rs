//! Loading: find the file, parse (errors with line and column), apply `--set`, check
//! that every number is finite and every array has the schema's length, then validate.

#[allow(unused_imports)]
use super::*;

/// A config as loaded: the parsed values, the effective TOML text and where it came from.
#[derive(Debug, Clone)]
pub struct LoadedConfig {
    /// Parsed and validated values.
    pub config: Config,
    /// The effective configuration (after `--set`) as TOML, copied into the run folder.
    pub effective_toml: String,
    /// File it was read from.
    pub path: PathBuf,
}

impl LoadedConfig {
    /// The whole configuration with every default filled in, as TOML (the run folder's
    /// `config.toml`; a checkpoint names its hash).
    pub fn resolved_toml(&self) -> String {
        toml::to_string(&self.config).unwrap_or_else(|_| self.effective_toml.clone())
    }

    /// Resolve a path given in the config relative to the config file's folder.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.path.parent().unwrap_or(Path::new(".")).join(p)
        }
    }
}

/// Folder of the configs that come with the program (`configs/` of the source tree).
pub const BUNDLED_CONFIGS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/configs");

/// Find a config named on the command line: the path as given, then `configs/NAME` in the
/// current folder, then NAME in the bundled configs folder ([`BUNDLED_CONFIGS`]).
pub fn find(path: &Path) -> Result<PathBuf> {
    if path.exists() {
        return Ok(path.to_path_buf());
    }
    let candidates = [Path::new("configs").join(path), Path::new(BUNDLED_CONFIGS).join(path)];
    if path.is_relative() {
        if let Some(c) = candidates.iter().find(|c| c.exists()) {
            return Ok(c.clone());
        }
    }
    Err(Error::Config(format!(
        "{}: no such config (looked for it as given, in ./configs/ and in {BUNDLED_CONFIGS})",
        path.display()
    )))
}

/// Read a config file, apply `KEY=VALUE` overrides, parse and validate.
pub fn load(path: &Path, overrides: &[String]) -> Result<LoadedConfig> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::Config(format!("{}: cannot read: {e}", path.display())))?;
    load_str(&text, path, overrides)
}

/// As [`load`], from text (`path` is used in messages and to resolve relative paths).
///
/// Checks, in order, each naming the key (and for syntax the line and column): TOML
/// syntax; the `--set` overrides; every number finite; known keys and types; arrays of
/// the length the schema has; then the physical checks of [`validate`].
pub fn load_str(text: &str, path: &Path, overrides: &[String]) -> Result<LoadedConfig> {
    let file = path.display().to_string();
    let mut value: toml::Table = text.parse().map_err(|e: toml::de::Error| Error::Config(format!("{file}: {}", describe_de_error(&e, text))))?;
    for o in overrides {
        apply_override(&mut value, o).map_err(|m| Error::Config(format!("{file}: --set {o}: {m}")))?;
    }
    non_finite(&toml::Value::Table(value.clone()), "").map_or(Ok(()), |m| Err(Error::Config(format!("{file}: {m}"))))?;
    let effective_toml = toml::to_string(&value).map_err(|e| Error::Config(format!("{file}: {e}")))?;
    // without overrides the user's own text is parsed, so that messages point at its lines
    let source = if overrides.is_empty() { text } else { effective_toml.as_str() };
    let config: Config = toml::from_str(source).map_err(|e: toml::de::Error| Error::Config(format!("{file}: {}", describe_de_error(&e, source))))?;
    let schema = toml::Value::try_from(&config).map_err(|e| Error::Config(format!("{file}: {e}")))?;
    array_lengths(&toml::Value::Table(value), &schema, "").map_or(Ok(()), |m| Err(Error::Config(format!("{file}: {m}"))))?;
    let loaded = LoadedConfig { config, effective_toml, path: path.to_path_buf() };
    validate(&loaded).map_err(|m| Error::Config(format!("{file}: {m}")))?;
    Ok(loaded)
}

fn join_key(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// The first number of a TOML tree that is NaN or infinite, as "key `a.b[2]` = nan: ...".
fn non_finite(v: &toml::Value, key: &str) -> Option<String> {
    match v {
        toml::Value::Float(x) if !x.is_finite() => Some(format!("key `{key}` = {x}: every number must be finite")),
        toml::Value::Table(t) => t.iter().find_map(|(k, v)| non_finite(v, &join_key(key, k))),
        toml::Value::Array(a) => a.iter().enumerate().find_map(|(i, v)| non_finite(v, &format!("{key}[{i}]"))),
        _ => None,
    }
}

/// The first array of the input whose length differs from the parsed config's (serde
/// would drop the extra elements of a fixed-size array without a word).
fn array_lengths(input: &toml::Value, parsed: &toml::Value, key: &str) -> Option<String> {
    match (input, parsed) {
        (toml::Value::Table(a), toml::Value::Table(b)) => a.iter().find_map(|(k, v)| b.get(k).and_then(|w| array_lengths(v, w, &join_key(key, k)))),
        (toml::Value::Array(a), toml::Value::Array(b)) if a.len() != b.len() => {
            Some(format!("key `{key}` has {} elements, expected {}", a.len(), b.len()))
        }
        (toml::Value::Array(a), toml::Value::Array(b)) => a.iter().zip(b).enumerate().find_map(|(i, (v, w))| array_lengths(v, w, &format!("{key}[{i}]"))),
        _ => None,
    }
}

/// Turn a TOML error into "message (line L, column C: `text` in section [s])" using the
/// span it points at.
fn describe_de_error(e: &toml::de::Error, text: &str) -> String {
    let msg = e.message().trim().to_string();
    if let Some(span) = e.span() {
        let start = span.start.min(text.len());
        let line_start = text[..start].rfind('\n').map(|i| i + 1).unwrap_or(0);
        let line_end = text[start..].find('\n').map(|i| start + i).unwrap_or(text.len());
        let line = text[line_start..line_end].trim();
        let line_no = text[..line_start].matches('\n').count() + 1;
        let column = text[line_start..start].chars().count() + 1;
        let header = text[..line_start].lines().rev().find(|l| l.trim_start().starts_with('[')).map(|l| l.trim().to_string());
        let section = header.as_ref().map(|h| format!(" in section {h}")).unwrap_or_default();
        // the key of a `name = value` line, with its section
        let key = line.split_once('=').map(|(k, _)| k.trim()).filter(|k| !k.is_empty() && !k.starts_with('[')).map(|k| {
            let sec = header.as_deref().unwrap_or("").trim_matches(|c| c == '[' || c == ']');
            if sec.is_empty() { format!("key `{k}`: ") } else { format!("key `{sec}.{k}`: ") }
        });
        format!("{}{msg} (line {line_no}, column {column}: `{line}`{section})", key.unwrap_or_default())
    } else {
        msg
    }
}

/// Apply one `a.b.c=VALUE` override; VALUE is parsed as TOML, or taken as a string.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> std::result::Result<(), String> {
    let (key, raw) = assignment.split_once('=').ok_or("expected KEY=VALUE")?;
    let key = key.trim();
    let raw = raw.trim();
    let value: toml::Value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap(),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("bad key `{key}`"));
    }
    let mut cur = table;
    for p in &parts[..parts.len() - 1] {
        let entry = cur.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(format!("`{p}` in `{key}` is not a section")),
        };
    }
    cur.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}
