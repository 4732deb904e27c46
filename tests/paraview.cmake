# RUN.xmf opens in ParaView with each of its readers (XDMFReader, Xdmf3ReaderS, Xdmf3ReaderT):
# a short run with snapshots, read back through pvbatch and compared with the HDF5 file.
# Needs Debian's paraview (pvbatch); without it the test is reported skipped (exit 77).
add_test(NAME "paraview: xdmf readers"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/xdmf_paraview.sh $<TARGET_FILE:chute>)
set_tests_properties("paraview: xdmf readers" PROPERTIES LABELS "paraview;dem" TIMEOUT 300
                     SKIP_RETURN_CODE 77)
