//! `armdyn models`: lists the shipped models.

use crate::failure::Failure;
use crate::output;
use crate::shipped::SHIPPED;

/// Prints one line per shipped model: name, number of links, angle convention and
/// description.
pub fn run() -> Result<(), Failure> {
    let width = SHIPPED.iter().map(|s| s.name.len()).max().unwrap_or(0);
    let mut text = String::new();
    for shipped in &SHIPPED {
        let model = shipped.model()?;
        let n = model.dof();
        let links = format!("{n} link{}", if n == 1 { "" } else { "s" });
        text.push_str(&format!(
            "{:<width$}  {links:<7}  {:<8}  {}\n",
            shipped.name,
            model.angles.as_str(),
            shipped.description()
        ));
    }
    output::print(&text)
}
