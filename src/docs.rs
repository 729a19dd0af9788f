//! The dataset layout, generated from the stages' own declarations (`garmentgen docs`); the
//! checked-in docs/dataset.md must list every column (a test checks it).

use crate::runner::ledger::LEDGER_COLUMNS;
use crate::runner::Pipeline;
use garmentgen_core::table::ColumnSpec;

const COLUMN_HEADER: &str = "| column | type | unit | meaning |\n|---|---|---|---|\n";

fn column_rows(columns: &[ColumnSpec]) -> String {
    columns
        .iter()
        .map(|c| {
            format!(
                "| `{}` | {} | {} | {} |\n",
                c.name,
                c.dtype.parquet_name(),
                c.unit,
                c.doc
            )
        })
        .collect()
}

/// Markdown tables of every stage's files and table columns, and of the ledger.
pub fn columns_markdown(p: &Pipeline) -> String {
    let mut s = String::new();
    for name in p.stage_names() {
        let st = p.stage(name).expect("known");
        let t = st.table();
        s += &format!("### `{name}/` (stage `{name}`)\n\n");
        let files = st.files();
        if files.is_empty() {
            s += "No files per sample: the table is the stage's output.\n";
        } else {
            s += &format!(
                "Per sample, in `{name}/{}/`:\n\n| file | content |\n|---|---|\n",
                st.sample_folder_pattern()
            );
        }
        for f in files {
            s += &format!("| `{}` | {} |\n", f.name, f.doc);
        }
        s += &format!(
            "\n`{name}/{}`, one row per finished sample:\n\n{COLUMN_HEADER}",
            t.file
        );
        s += &column_rows(&t.columns);
        s += "\n";
    }
    s += &format!("### `.garmentgen/ledger/<stage>.parquet`\n\n{COLUMN_HEADER}");
    s += &column_rows(LEDGER_COLUMNS);
    s
}
