//! Errors located in the file: TOML errors with the nearest key, library errors at the line
//! of the key they name.

#[allow(unused_imports)]
use super::*;

/// Rewrites a TOML/serde error: keeps its line and column, shortens long echoed keys and
/// suggests the nearest key.
pub(crate) fn describe_toml_error(e: &toml::de::Error, text: &str) -> anyhow::Error {
    let message = e.message().to_string();
    let location = e
        .span()
        .map(|span| {
            let (line, col) = line_col(text, span.start);
            format!(" at line {line}, column {col}")
        })
        .unwrap_or_default();
    let hint = suggest_key(&message).unwrap_or_default();
    anyhow!(
        "problem file error{location}: {}{hint}",
        shorten_quoted(&message)
    )
}

/// Replaces every back-quoted part longer than [`MAX_ECHO`] characters by its start and length.
pub(crate) fn shorten_quoted(message: &str) -> String {
    message
        .split('`')
        .enumerate()
        .map(|(i, part)| {
            let chars = part.chars().count();
            if i % 2 == 1 && chars > MAX_ECHO {
                let head: String = part.chars().take(MAX_ECHO / 2).collect();
                format!("{head}… ({chars} characters)")
            } else {
                part.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("`")
}

/// For serde's "unknown field `x`, expected one of `a`, `b`" finds the nearest expected key.
pub(crate) fn suggest_key(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    let (unknown, expected) = rest.split_once('`')?;
    if unknown.len() > MAX_ECHO {
        return None;
    }
    let candidates: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
    let best = candidates
        .iter()
        .map(|c| (strsim::damerau_levenshtein(unknown, c), *c))
        .min()?;
    (best.0 <= 3.max(unknown.len() / 2)).then(|| format!(" — did you mean `{}`?", best.1))
}

pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset.min(text.len())).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let col = before.chars().count()
        - before
            .rfind('\n')
            .map_or(0, |i| before[..=i].chars().count())
        + 1;
    (line, col)
}

/// Adds the line of the key a library error names (`limits.velocity[2]` → the line of the
/// third value of `velocity` under `[limits]`), from the spans of the parsed document.
pub fn locate_library_error(e: anyhow::Error, text: &str) -> anyhow::Error {
    let field = match e.downcast_ref::<ctopp::Error>() {
        Some(ctopp::Error::InvalidInput { field, .. }) => file_key(field),
        Some(ctopp::Error::LimitsNotHeld { ran_out, .. }) => {
            let key = match ran_out {
                ctopp::error::GuaranteeBudget::GridPoints { .. } => "[grid] max_points",
                ctopp::error::GuaranteeBudget::Rounds { .. } => "[guarantee] max_rounds",
            };
            // the reason first, then where to change it (a context would print before it)
            return anyhow::anyhow!(
                "{e:#}; in the problem file that is {key} or [guarantee] tolerance, and `--plain` gives the plain grid solution"
            );
        }
        _ => return e,
    };
    match key_line(text, &field) {
        Some(line) => e.context(format!("problem file line {line} (`{field}`)")),
        None => e,
    }
}

/// The problem file's key for a library field: the settings of the pipeline and the guaranteed
/// mode sit in other tables of the file; the problem's own fields have the file's names.
pub(crate) fn file_key(field: &str) -> String {
    match field {
        "rate_hz" => "output.rate_hz".into(),
        "guarantee.max_points" => "grid.max_points".into(),
        "solver.solver" => "solver.name".into(),
        other => other.into(),
    }
}

/// Line (1-based) of the value a field path names (`table.key`, `table.key[i]`,
/// `table.key[i][j]`), or of the nearest enclosing key or table that the file sets.
pub fn key_line(text: &str, field: &str) -> Option<usize> {
    let doc = DeTable::parse(text).ok()?;
    let span = field_span(doc.get_ref(), field)?;
    Some(line_col(text, span.start).0)
}

/// The span of the deepest part of `field` present in the document.
pub(crate) fn field_span(doc: &DeTable<'_>, field: &str) -> Option<Range<usize>> {
    let mut steps = Vec::new();
    for part in field.split('.') {
        let mut pieces = part.split('[');
        steps.push(Step::Key(pieces.next()?));
        for index in pieces {
            steps.push(Step::Index(index.trim_end_matches(']').parse().ok()?));
        }
    }
    let (Step::Key(first), rest) = steps.split_first()? else {
        return None;
    };
    let mut at: &Spanned<DeValue<'_>> = doc.get(*first)?;
    for step in rest {
        let next = match (step, at.get_ref()) {
            (Step::Key(k), DeValue::Table(t)) => t.get(*k),
            (Step::Index(i), DeValue::Array(a)) => a.as_ref().get(*i),
            _ => None,
        };
        match next {
            Some(n) => at = n,
            None => break,
        }
    }
    Some(at.span())
}

/// One step of a field path: a key, or an index into an array.
pub(crate) enum Step<'a> {
    Key(&'a str),
    Index(usize),
}
