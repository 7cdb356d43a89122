//! The generated tables of docs/results.md: blocks between `<!-- skyform paper: NAME -->`
//! and `<!-- /skyform paper: NAME -->`, rewritten by `skyform paper --readme docs/results.md`
//! and compared with a fresh run by the tests (so the tables cannot go stale).

use anyhow::{anyhow, Result};

/// The opening marker of block `name` of command `tag` ("paper", "encounters").
pub fn open_tagged(tag: &str, name: &str) -> String {
    format!("<!-- skyform {tag}: {name} -->")
}

fn close_tagged(tag: &str, name: &str) -> String {
    format!("<!-- /skyform {tag}: {name} -->")
}

fn open(name: &str) -> String {
    open_tagged("paper", name)
}

#[cfg(test)]
fn close(name: &str) -> String {
    close_tagged("paper", name)
}

/// What `skyform paper` writes to `readme.md`: a title, what the file is, and each block
/// under its own heading (the markers, invisible in a rendered page, stay around each
/// block so the file can be compared with docs/results.md).
pub fn render(blocks: &[(&str, String)]) -> String {
    let mut s = String::from(
        "# Generated tables\n\nThe tables `skyform paper` measured, as they appear in \
         docs/results.md (`skyform paper --readme docs/results.md` writes them there). \
         report.md explains each claim, its criterion and its runs.\n\n",
    );
    let body = blocks
        .iter()
        .map(|(name, body)| {
            format!(
                "## {name}\n\n{}\n{}{}\n",
                open(name),
                body,
                close_tagged("paper", name)
            )
        })
        .collect::<Vec<_>>()
        .join("\n");
    s.push_str(&body);
    s
}

/// The body of block `name` in `text`, if both markers are there.
#[cfg(test)]
fn block<'a>(text: &'a str, name: &str) -> Option<&'a str> {
    let (o, c) = (open(name), close(name));
    let start = text.find(&o)? + o.len();
    let end = start + text[start..].find(&c)?;
    Some(text[start..end].trim_start_matches('\n'))
}

/// `text` with each block's body replaced; every block must already be marked in it.
pub fn splice(text: &str, blocks: &[(&str, String)]) -> Result<String> {
    splice_tagged(text, "paper", blocks)
}

/// [`splice`] for the blocks of command `tag`.
pub fn splice_tagged(text: &str, tag: &str, blocks: &[(&str, String)]) -> Result<String> {
    let mut out = text.to_string();
    for (name, body) in blocks {
        let (o, c) = (open_tagged(tag, name), close_tagged(tag, name));
        let start = out
            .find(&o)
            .ok_or_else(|| anyhow!("the file has no `{o}` marker"))?
            + o.len();
        let end = start
            + out[start..]
                .find(&c)
                .ok_or_else(|| anyhow!("the file's `{o}` block has no `{c}`"))?;
        out.replace_range(start..end, &format!("\n{body}"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::{block, render, splice};

    #[test]
    fn splice_replaces_only_the_marked_blocks() {
        let text = "intro\n<!-- skyform paper: a -->\nold\n<!-- /skyform paper: a -->\noutro\n";
        let blocks = [("a", "| new |\n".to_string())];
        let new = splice(text, &blocks).unwrap();
        assert_eq!(
            new,
            "intro\n<!-- skyform paper: a -->\n| new |\n<!-- /skyform paper: a -->\noutro\n"
        );
        assert_eq!(block(&new, "a"), Some("| new |\n"));
        let rendered = render(&blocks);
        assert_eq!(block(&rendered, "a"), Some("| new |\n"));
        // a readable file: a title, what it is, a heading per table
        assert!(rendered.starts_with("# Generated tables\n"), "{rendered}");
        assert!(rendered.contains("## a\n"), "{rendered}");
        assert!(splice("no markers", &blocks).is_err());
    }
}
