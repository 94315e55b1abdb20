//! The arm type names armdyn derives from model names.

use armdyn_codegen::type_name_for;

#[test]
fn model_names_become_type_names_that_compile() {
    assert_eq!(type_name_for("two_link"), "TwoLinkArm");
    assert_eq!(type_name_for("double_pendulum"), "DoublePendulum");
    assert_eq!(type_name_for("human-arm"), "HumanArm");
    assert_eq!(type_name_for("3dof"), "Arm3dof");
    // `T` is the generated items' scalar parameter (`struct T<T>` would not compile) and `Self`
    // a keyword.
    assert_eq!(type_name_for("t"), "TArm");
    assert_eq!(type_name_for("self"), "SelfArm");
    assert_eq!(type_name_for("ts"), "Ts");
}
