// Being written: see core/include/core/shapes.h
