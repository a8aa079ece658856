# The library's layers, lowest first: a file of one layer may include only headers of its own
# layer and the layers before it. lib/CMakeLists.txt builds them in this order, tests/ lists
# their tests in it, and tests/layering/check_layering.sh checks every #include against it. A
# new layer folder under lib/include/handretarget or lib/src must be added here (on one line).
set(HANDRETARGET_LAYERS core nn models data rig synergy io train serve export)
