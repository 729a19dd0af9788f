//! The dataset layout, generated from the stages' own declarations (`garmentgen docs`); the
//! checked-in docs/dataset.md must list every column (a test checks it).

use crate::runner::ledger::LEDGER_COLUMNS;
use crate::runner::Pipeline;

/// Markdown tables of every stage's files and table columns, and of the ledger.
pub fn columns_markdown(p: &Pipeline) -> String {
    let mut s = String::new();
    for name in p.stage_names() {
        let st = p.stage(name).expect("known");
        let t = st.table();
        s += &format!("### `{name}/` (stage `{name}`)\n\nPer sample, in `{name}/<sample_id>/`:\n\n| file | content |\n|---|---|\n");
        for f in st.files() {
            s += &format!("| `{}` | {} |\n", f.name, f.doc);
        }
        s += &format!("\n`{name}/{}`, one row per finished sample:\n\n| column | type | unit | meaning |\n|---|---|---|---|\n", t.file);
        for c in &t.columns {
            s += &format!(
                "| `{}` | {} | {} | {} |\n",
                c.name,
                c.dtype.parquet_name(),
                c.unit,
                c.doc
            );
        }
        s += "\n";
    }
    s += "### `.garmentgen/ledger/<stage>.parquet`\n\n| column | type | unit | meaning |\n|---|---|---|---|\n";
    for c in LEDGER_COLUMNS {
        s += &format!(
            "| `{}` | {} | {} | {} |\n",
            c.name,
            c.dtype.parquet_name(),
            c.unit,
            c.doc
        );
    }
    s
}
