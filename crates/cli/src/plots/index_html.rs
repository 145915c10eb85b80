//! `index.html`: one page with the results table and every plot, for a
//! browser opened on the plots folder (the SVGs are linked beside it).

use super::PlotData;

/// Text safe inside HTML.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page for `data` showing `figures` (file name, caption).
pub fn page(data: &PlotData, figures: &[(String, String)]) -> String {
    let (header, rows) = &data.table;
    let mut html = String::new();
    html.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    html.push_str(&format!(
        "<title>gpcal calibration: {}</title>\n",
        escape(data.robot)
    ));
    html.push_str(
        "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}\
         table{border-collapse:collapse}td,th{padding:.25em .7em;border-bottom:1px solid #ccc}\
         td{text-align:right;font-variant-numeric:tabular-nums}td:first-child{text-align:left}\
         tr.best{font-weight:bold}img{max-width:100%;border:1px solid #eee}\
         figure{margin:2em 0}</style>\n</head>\n<body>\n",
    );
    html.push_str(&format!(
        "<h1>Calibration of {}</h1>\n<table>\n<tr>",
        escape(data.robot)
    ));
    for h in header {
        html.push_str(&format!("<th>{}</th>", escape(h)));
    }
    html.push_str("</tr>\n");
    for (k, row) in rows.iter().enumerate() {
        let class = if k == data.best {
            " class=\"best\""
        } else {
            ""
        };
        html.push_str(&format!("<tr{class}>"));
        for cell in row {
            html.push_str(&format!("<td>{}</td>", escape(cell)));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n");
    for note in &data.notes {
        html.push_str(&format!("<p>{}</p>\n", escape(note)));
    }
    for (file, caption) in figures {
        html.push_str(&format!(
            "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n",
            escape(file),
            escape(caption),
            escape(caption)
        ));
    }
    html.push_str("</body>\n</html>\n");
    html
}
