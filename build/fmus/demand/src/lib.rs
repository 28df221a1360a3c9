//! EhaDemand FMU shared library: the fmi2 and fmi3 symbols for [`eha::fmu::EhaDemand`].
#![allow(non_snake_case)] // the library is named after the modelIdentifier, as FMI requires

eha::export_fmi2!(eha::fmu::EhaDemand);
eha::export_fmi3!(eha::fmu::EhaDemand);
