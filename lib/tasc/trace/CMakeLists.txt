# Trial traces (CSV per control tick) and the importer for the TASC authors' recordings.
tasc_module(NAME trace DEPS tasc::geometry)
