//! EhaArmPlant FMU shared library: the fmi2 and fmi3 symbols for [`eha::fmu::EhaArmPlant`].
#![allow(non_snake_case)] // the library is named after the modelIdentifier, as FMI requires

eha::export_fmi2!(eha::fmu::EhaArmPlant);
eha::export_fmi3!(eha::fmu::EhaArmPlant);
