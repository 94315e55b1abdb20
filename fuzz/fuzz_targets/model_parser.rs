//! The model parser's contract on arbitrary bytes: it never panics; a source it accepts is a
//! valid model that writes back to the same model; a source it rejects names at least one
//! problem, each at a line and column inside the source (or line 0 for text that is not
//! UTF-8, which `from_toml_str` cannot be given).

#![no_main]

use armdyn_model::Model;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    match Model::from_toml_str(src, "fuzz.toml") {
        Ok(model) => {
            assert_eq!(model.validate(), Ok(()));
            assert!(model.dof() >= 1);
            let text = model.to_toml_string();
            let back = Model::from_toml_str(&text, "fuzz.toml").expect("written model reads back");
            assert_eq!(back, model, "written:\n{text}");
        }
        Err(err) => {
            assert!(!err.problems.is_empty());
            let lines: Vec<&str> = src.split('\n').collect();
            for p in &err.problems {
                let width = lines
                    .get(p.line.wrapping_sub(1))
                    .map(|l| l.chars().count())
                    .unwrap_or_else(|| panic!("line {} of {}: {}", p.line, lines.len(), p.message));
                assert!(
                    p.column >= 1 && p.column <= width + 1,
                    "column {} of {}: {}",
                    p.column,
                    width,
                    p.message
                );
            }
        }
    }
});
