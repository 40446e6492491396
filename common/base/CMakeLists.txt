scrollgrid_module(base)
