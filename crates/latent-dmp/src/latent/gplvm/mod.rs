//! GPLVM family (GPmat/fgplvm): plain GPLVM, back constraints, GPDM dynamics, SS-GPLVM.
