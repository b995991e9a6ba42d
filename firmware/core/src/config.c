/* SPDX-License-Identifier: MIT */
/* config.c - what the compiled core was built with (orient/config.h), for consumers to check against. */
#include "orient/config.h"

unsigned orient_real_size(void)
{
    return (unsigned)sizeof(orient_real);
}
