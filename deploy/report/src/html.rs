//! A finished run's report as one self-contained HTML page (`DIR/report.html`, written by every
//! report and again by `swarm report DIR`): the tables and text of `report.md` with its figures
//! embedded, so the page can be mailed or attached alone. Only the Markdown our reports use is
//! understood: headings, paragraphs, lists, tables, images, `code` and **bold**.

use anyhow::Context;
use base64::prelude::{Engine as _, BASE64_STANDARD};
use std::path::{Path, PathBuf};

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Inline markup of one already-escaped line.
fn inline(s: &str) -> String {
    let mut out = String::new();
    let mut code = false;
    let mut bold = false;
    let mut rest = s;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("**") {
            out.push_str(if bold { "</b>" } else { "<b>" });
            bold = !bold;
            rest = r;
        } else if let Some(r) = rest.strip_prefix('`') {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
            rest = r;
        } else {
            let c = rest.chars().next().unwrap_or(' ');
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    if code {
        out.push_str("</code>");
    }
    if bold {
        out.push_str("</b>");
    }
    out
}

/// `src` as the page shows it: `image` may turn a file into a `data:` URI.
pub fn markdown_to_html(md: &str, title: &str, image: &dyn Fn(&str) -> String) -> String {
    let mut body = String::new();
    let mut in_list = false;
    let mut table: Vec<Vec<String>> = Vec::new();
    let flush_table = |table: &mut Vec<Vec<String>>, body: &mut String| {
        if table.is_empty() {
            return;
        }
        body.push_str("<table>\n");
        for (i, row) in table.iter().enumerate() {
            let tag = if i == 0 { "th" } else { "td" };
            body.push_str("<tr>");
            for cell in row {
                body.push_str(&format!("<{tag}>{}</{tag}>", inline(&escape(cell.trim()))));
            }
            body.push_str("</tr>\n");
        }
        body.push_str("</table>\n");
        table.clear();
    };
    for line in md.lines() {
        let t = line.trim_end();
        if t.starts_with('|') {
            let cells: Vec<String> = t.trim_matches('|').split('|').map(str::to_string).collect();
            let separator = cells.iter().all(|c| {
                c.trim().chars().all(|ch| matches!(ch, '-' | ':')) && !c.trim().is_empty()
            });
            if !separator {
                table.push(cells);
            }
            continue;
        }
        flush_table(&mut table, &mut body);
        if let Some(item) = t.strip_prefix("- ") {
            if !in_list {
                body.push_str("<ul>\n");
                in_list = true;
            }
            body.push_str(&format!("<li>{}</li>\n", inline(&escape(item))));
            continue;
        }
        if in_list {
            body.push_str("</ul>\n");
            in_list = false;
        }
        if t.is_empty() {
            continue;
        }
        if let Some(img) = t.strip_prefix("![") {
            if let Some((alt, rest)) = img.split_once("](") {
                let src = rest.trim_end_matches(')');
                body.push_str(&format!(
                    "<p><img src=\"{}\" alt=\"{}\" style=\"max-width:100%\"></p>\n",
                    escape(&image(src)),
                    escape(alt)
                ));
                continue;
            }
        }
        let level = t.chars().take_while(|c| *c == '#').count();
        if (1..=4).contains(&level) && t[level..].starts_with(' ') {
            body.push_str(&format!(
                "<h{level}>{}</h{level}>\n",
                inline(&escape(t[level..].trim()))
            ));
        } else {
            body.push_str(&format!("<p>{}</p>\n", inline(&escape(t))));
        }
    }
    flush_table(&mut table, &mut body);
    if in_list {
        body.push_str("</ul>\n");
    }
    format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n\
         <style>body{{font:14px/1.4 system-ui,sans-serif;max-width:1100px;margin:20px auto;padding:0 12px}}\
         table{{border-collapse:collapse;margin:8px 0}}td,th{{border:1px solid #ccc;padding:3px 6px}}\
         th{{background:#eceff1}}code{{background:#f4f4f4;padding:0 3px}}</style></head>\n<body>\n{body}</body></html>\n",
        escape(title)
    )
}

/// Writes `DIR/report.html` from `DIR/report.md`; returns its path.
pub fn write(dir: &Path) -> anyhow::Result<PathBuf> {
    let md_path = dir.join("report.md");
    let md = std::fs::read_to_string(&md_path).with_context(|| {
        format!(
            "{} not found: give the output folder of `swarm experiment` or `swarm run`",
            md_path.display()
        )
    })?;
    let title = md
        .lines()
        .find_map(|l| l.strip_prefix("# "))
        .unwrap_or("swarm report")
        .to_string();
    // A PNG beside the report goes into the page itself.
    let embed = |src: &str| {
        let path = dir.join(src);
        match std::fs::read(&path) {
            Ok(bytes) if src.ends_with(".png") && !src.contains('/') => {
                format!("data:image/png;base64,{}", BASE64_STANDARD.encode(bytes))
            }
            _ => src.to_string(),
        }
    };
    let out = dir.join("report.html");
    std::fs::write(&out, markdown_to_html(&md, &title, &embed))
        .with_context(|| format!("writing {}", out.display()))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_headings_images_and_escaping() {
        let md = "# Title <x>\n\n| a | b |\n|---:|---|\n| 1 | **2** |\n\n![ECDF](ecdf.png)\n\n- item `x`\n";
        let h = markdown_to_html(md, "t", &|s| s.to_string());
        assert!(h.contains("<h1>Title &lt;x&gt;</h1>"));
        assert!(h.contains("<tr><th>a</th><th>b</th></tr>"));
        assert!(h.contains("<td><b>2</b></td>"));
        assert!(!h.contains("---"));
        assert!(h.contains("<img src=\"ecdf.png\""));
        assert!(h.contains("<li>item <code>x</code></li>"));
    }
}
