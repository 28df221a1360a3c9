//! Proves the crate's hand-declared FMI 2.0 ABI against the standard's headers: every generic
//! export coerces to the bindgen-generated `fmi2XXXTYPE` function-pointer type of `fmi-sys`
//! (a mismatch in any argument or return type fails to compile), and the callback struct, the
//! enum constants and the platform strings agree.

#[path = "../../../src/fmi2/tests/common/mod.rs"]
mod fmi2_common;

use eha::fmi2::abi as a;
use eha::fmi2::types as t;
use fmi_sys::fmi2 as s;

/// Compile-time check for one model type.
fn check_model<M: eha::fmi2::Model>() {
    let _: s::fmi2GetTypesPlatformTYPE = Some(a::get_types_platform);
    let _: s::fmi2GetVersionTYPE = Some(a::get_version);
    let _: s::fmi2SetDebugLoggingTYPE = Some(a::set_debug_logging::<M>);
    // The callback struct is a nominal type: its layout is compared field by field below, and
    // this shim checks every other argument of fmi2Instantiate.
    unsafe extern "C" fn instantiate<M: eha::fmi2::Model>(
        name: t::fmi2String,
        ty: t::fmi2Type,
        guid: t::fmi2String,
        resources: t::fmi2String,
        functions: *const s::fmi2CallbackFunctions,
        visible: t::fmi2Boolean,
        logging_on: t::fmi2Boolean,
    ) -> t::fmi2Component {
        let f: unsafe extern "C" fn(
            t::fmi2String,
            t::fmi2Type,
            t::fmi2String,
            t::fmi2String,
            *const t::fmi2CallbackFunctions,
            t::fmi2Boolean,
            t::fmi2Boolean,
        ) -> t::fmi2Component = a::instantiate::<M>;
        unsafe {
            f(
                name,
                ty,
                guid,
                resources,
                functions.cast(),
                visible,
                logging_on,
            )
        }
    }
    let _: s::fmi2InstantiateTYPE = Some(instantiate::<M>);
    let _: s::fmi2FreeInstanceTYPE = Some(a::free_instance::<M>);
    let _: s::fmi2SetupExperimentTYPE = Some(a::setup_experiment::<M>);
    let _: s::fmi2EnterInitializationModeTYPE = Some(a::enter_initialization_mode::<M>);
    let _: s::fmi2ExitInitializationModeTYPE = Some(a::exit_initialization_mode::<M>);
    let _: s::fmi2TerminateTYPE = Some(a::terminate::<M>);
    let _: s::fmi2ResetTYPE = Some(a::reset::<M>);
    let _: s::fmi2GetRealTYPE = Some(a::get_real::<M>);
    let _: s::fmi2GetIntegerTYPE = Some(a::get_integer::<M>);
    let _: s::fmi2GetBooleanTYPE = Some(a::get_boolean::<M>);
    let _: s::fmi2GetStringTYPE = Some(a::get_string::<M>);
    let _: s::fmi2SetRealTYPE = Some(a::set_real::<M>);
    let _: s::fmi2SetIntegerTYPE = Some(a::set_integer::<M>);
    let _: s::fmi2SetBooleanTYPE = Some(a::set_boolean::<M>);
    let _: s::fmi2SetStringTYPE = Some(a::set_string::<M>);
    let _: s::fmi2GetFMUstateTYPE = Some(a::get_fmu_state::<M>);
    let _: s::fmi2SetFMUstateTYPE = Some(a::set_fmu_state::<M>);
    let _: s::fmi2FreeFMUstateTYPE = Some(a::free_fmu_state::<M>);
    let _: s::fmi2SerializedFMUstateSizeTYPE = Some(a::serialized_fmu_state_size::<M>);
    let _: s::fmi2SerializeFMUstateTYPE = Some(a::serialize_fmu_state::<M>);
    let _: s::fmi2DeSerializeFMUstateTYPE = Some(a::de_serialize_fmu_state::<M>);
    let _: s::fmi2GetDirectionalDerivativeTYPE = Some(a::get_directional_derivative::<M>);
    let _: s::fmi2SetRealInputDerivativesTYPE = Some(a::set_real_input_derivatives::<M>);
    let _: s::fmi2GetRealOutputDerivativesTYPE = Some(a::get_real_output_derivatives::<M>);
    let _: s::fmi2DoStepTYPE = Some(a::do_step::<M>);
    let _: s::fmi2CancelStepTYPE = Some(a::cancel_step::<M>);
    let _: s::fmi2GetStatusTYPE = Some(a::get_status::<M>);
    let _: s::fmi2GetRealStatusTYPE = Some(a::get_real_status::<M>);
    let _: s::fmi2GetIntegerStatusTYPE = Some(a::get_integer_status::<M>);
    let _: s::fmi2GetBooleanStatusTYPE = Some(a::get_boolean_status::<M>);
    let _: s::fmi2GetStringStatusTYPE = Some(a::get_string_status::<M>);
}

#[test]
fn every_export_has_the_signature_of_the_standard_header() {
    check_model::<fmi2_common::Toy>();
    check_model::<eha::fmu::EhaArmPlant>();
    check_model::<eha::fmu::EhaController>();
}

#[test]
fn types_constants_and_callback_layout_match_the_header() {
    // Type aliases: these assignments compile only if the types are identical.
    let _: s::fmi2Component = std::ptr::null_mut::<std::ffi::c_void>() as t::fmi2Component;
    let _: s::fmi2CallbackLogger = None::<eha::fmi2::log::LoggerFn>;
    let v: t::fmi2ValueReference = 0;
    let _: s::fmi2ValueReference = v;
    let b: t::fmi2Boolean = t::fmi2True;
    let _: s::fmi2Boolean = b;
    let r: t::fmi2Real = 0.0;
    let _: s::fmi2Real = r;
    let i: t::fmi2Integer = 0;
    let _: s::fmi2Integer = i;
    let c: t::fmi2Byte = 0;
    let _: s::fmi2Byte = c;

    assert_eq!(t::fmi2OK, s::fmi2Status_fmi2OK);
    assert_eq!(t::fmi2Warning, s::fmi2Status_fmi2Warning);
    assert_eq!(t::fmi2Discard, s::fmi2Status_fmi2Discard);
    assert_eq!(t::fmi2Error, s::fmi2Status_fmi2Error);
    assert_eq!(t::fmi2Fatal, s::fmi2Status_fmi2Fatal);
    assert_eq!(t::fmi2Pending, s::fmi2Status_fmi2Pending);
    assert_eq!(t::fmi2ModelExchange, s::fmi2Type_fmi2ModelExchange);
    assert_eq!(t::fmi2CoSimulation, s::fmi2Type_fmi2CoSimulation);
    assert_eq!(t::fmi2DoStepStatus, s::fmi2StatusKind_fmi2DoStepStatus);
    assert_eq!(t::fmi2PendingStatus, s::fmi2StatusKind_fmi2PendingStatus);
    assert_eq!(
        t::fmi2LastSuccessfulTime,
        s::fmi2StatusKind_fmi2LastSuccessfulTime
    );
    assert_eq!(t::fmi2Terminated, s::fmi2StatusKind_fmi2Terminated);
    assert_eq!(t::fmi2True as u32, s::fmi2True);
    assert_eq!(t::fmi2False as u32, s::fmi2False);
    assert_eq!(t::fmi2Version.to_bytes_with_nul(), s::fmi2Version);
    assert_eq!(
        t::fmi2TypesPlatform.to_bytes_with_nul(),
        s::fmi2TypesPlatform
    );

    use std::mem::{align_of, offset_of, size_of};
    assert_eq!(
        size_of::<t::fmi2CallbackFunctions>(),
        size_of::<s::fmi2CallbackFunctions>()
    );
    assert_eq!(
        align_of::<t::fmi2CallbackFunctions>(),
        align_of::<s::fmi2CallbackFunctions>()
    );
    assert_eq!(
        offset_of!(t::fmi2CallbackFunctions, logger),
        offset_of!(s::fmi2CallbackFunctions, logger)
    );
    assert_eq!(
        offset_of!(t::fmi2CallbackFunctions, allocateMemory),
        offset_of!(s::fmi2CallbackFunctions, allocateMemory)
    );
    assert_eq!(
        offset_of!(t::fmi2CallbackFunctions, freeMemory),
        offset_of!(s::fmi2CallbackFunctions, freeMemory)
    );
    assert_eq!(
        offset_of!(t::fmi2CallbackFunctions, stepFinished),
        offset_of!(s::fmi2CallbackFunctions, stepFinished)
    );
    assert_eq!(
        offset_of!(t::fmi2CallbackFunctions, componentEnvironment),
        offset_of!(s::fmi2CallbackFunctions, componentEnvironment)
    );
}
