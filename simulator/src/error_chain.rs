//! An error and its causes as one line of text, for messages and records.

/// `err` and its chain of sources, `: `-separated (as anyhow's `{:#}`),
/// leaving out a cause whose text the message already carries: errors that
/// quote their source in their own message would otherwise print it twice.
pub fn error_chain(err: &(dyn std::error::Error + 'static)) -> String {
    let mut msg = String::new();
    let mut cause = Some(err);
    while let Some(e) = cause {
        let c = e.to_string();
        if !msg.contains(&c) {
            if !msg.is_empty() {
                msg.push_str(": ");
            }
            msg.push_str(&c);
        }
        cause = e.source();
    }
    msg
}

#[cfg(test)]
mod tests {
    use super::error_chain;

    #[derive(Debug, thiserror::Error)]
    #[error("reading {path}: {source}")]
    struct Quoting {
        path: &'static str,
        source: std::io::Error,
    }

    #[derive(Debug, thiserror::Error)]
    #[error("loading the model")]
    struct Outer(#[source] Quoting);

    #[test]
    fn causes_are_joined_once() {
        let e = Outer(Quoting {
            path: "m.json",
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        });
        assert_eq!(
            error_chain(&e),
            "loading the model: reading m.json: no such file"
        );
    }
}
