// Being written: see core/include/core/obj.h
