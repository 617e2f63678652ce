use pickcell::cell::Cell;
fn main() {
    let cell = Cell::default_cell().unwrap();
    let g = &cell.file.grasps[0];
    for op in [5.6e-3, 16e-3, 40e-3] {
        let s = cell.gripper.solids(op).unwrap();
        for (name, sh) in &s.solids {
            let b = sh.local_box();
            println!(
                "opening {op} {name}: centre {:?} half {:?}",
                b.centre, b.half
            );
        }
    }
    let _ = g;
}
