use armdyn_symbolic::print::{Grouping, Printer, Syntax};
fn main() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/two_link.toml");
    let model = armdyn_model::Model::from_file(&path).unwrap();
    let t = std::time::Instant::now();
    let d = armdyn_symbolic::derive(&model).unwrap();
    eprintln!("derived in {:?}", t.elapsed());
    let p = Printer::new(&d.symbols, Syntax::Unicode);
    for (j, row) in d.mass_matrix.iter().enumerate() {
        for (k, e) in row.iter().enumerate() {
            println!("M{}{} = {}", j + 1, k + 1, p.expr(e, Grouping::ByMass));
        }
    }
    for (j, e) in d.coriolis.iter().enumerate() {
        println!("C{} = {}", j + 1, p.expr(e, Grouping::ByTrig));
    }
    for (j, e) in d.gravity.iter().enumerate() {
        println!("G{} = {}", j + 1, p.expr(e, Grouping::ByTrig));
    }
    for (j, e) in d.damping.iter().enumerate() {
        println!("D{} = {}", j + 1, p.expr(e, Grouping::ByTrig));
    }
    println!("T = {}", p.expr(&d.kinetic, Grouping::ByMotion));
    println!("U = {}", p.expr(&d.potential, Grouping::ByTrig));
}
