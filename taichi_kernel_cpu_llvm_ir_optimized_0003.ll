; ModuleID = 'kernel'
source_filename = "kernel"
target datalayout = "e-m:e-p270:32:32-p271:32:32-p272:64:64-i64:64-f80:128-n8:16:32:64-S128"
target triple = "x86_64-pc-linux-gnu"

%0 = type { %struct.RuntimeContext.42*, void (%struct.RuntimeContext.42*, i8*)*, void (%struct.RuntimeContext.42*, i8*, i32)*, void (%struct.RuntimeContext.42*, i8*)*, i64, i32, i32, i32, i32 }
%struct.RuntimeContext.42 = type { i8*, %struct.LLVMRuntime.41*, i32, i64* }
%struct.LLVMRuntime.41 = type { %struct.PreallocatedMemoryChunk.36, %struct.PreallocatedMemoryChunk.36, i8* (i8*, i64, i64)*, void (i8*)*, void (i8*, ...)*, i32 (i8*, i64, i8*, %struct.__va_list_tag.37*)*, i8*, [512 x i8*], [512 x i64], i8*, void (i8*, i32, i32, i8*, void (i8*, i32, i32)*)*, [1024 x %struct.ListManager.38*], [1024 x %struct.NodeManager.39*], [1024 x i8*], i8*, %struct.RandState.40*, i8*, void (i8*, i8*)*, void (i8*)*, [2048 x i8], [32 x i64], i32, i64, i8*, i32, i32, i64 }
%struct.PreallocatedMemoryChunk.36 = type { i8*, i8*, i64 }
%struct.__va_list_tag.37 = type { i32, i32, i8*, i8* }
%struct.ListManager.38 = type { [131072 x i8*], i64, i64, i32, i32, i32, %struct.LLVMRuntime.41* }
%struct.NodeManager.39 = type <{ %struct.LLVMRuntime.41*, i32, i32, i32, i32, %struct.ListManager.38*, %struct.ListManager.38*, %struct.ListManager.38*, i32, [4 x i8] }>
%struct.RandState.40 = type { i32, i32, i32, i32, i32 }

; Function Attrs: mustprogress nofree norecurse nosync nounwind willreturn
define void @ext_arr_to_ndarray_matrix_c26_0_kernel_0_serial(%struct.RuntimeContext.42* nocapture readonly %context) local_unnamed_addr #0 {
entry:
  %0 = bitcast %struct.RuntimeContext.42* %context to { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }**
  %1 = load { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }*, { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }** %0, align 8
  %2 = getelementptr { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }, { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }* %1, i64 0, i32 1, i32 0, i32 0
  %3 = load i32, i32* %2, align 4
  %4 = getelementptr inbounds %struct.RuntimeContext.42, %struct.RuntimeContext.42* %context, i64 0, i32 1
  %5 = load %struct.LLVMRuntime.41*, %struct.LLVMRuntime.41** %4, align 8
  %6 = getelementptr inbounds %struct.LLVMRuntime.41, %struct.LLVMRuntime.41* %5, i64 0, i32 14
  %7 = load i8*, i8** %6, align 8
  %8 = getelementptr inbounds i8, i8* %7, i64 8
  %9 = bitcast i8* %8 to i32*
  store i32 %3, i32* %9, align 4
  %10 = load { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }*, { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }** %0, align 8
  %11 = getelementptr { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }, { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }* %10, i64 0, i32 1, i32 0, i32 1
  %12 = load i32, i32* %11, align 4
  %13 = load %struct.LLVMRuntime.41*, %struct.LLVMRuntime.41** %4, align 8
  %14 = getelementptr inbounds %struct.LLVMRuntime.41, %struct.LLVMRuntime.41* %13, i64 0, i32 14
  %15 = load i8*, i8** %14, align 8
  %16 = getelementptr inbounds i8, i8* %15, i64 4
  %17 = bitcast i8* %16 to i32*
  store i32 %12, i32* %17, align 4
  %18 = mul i32 %12, %3
  %19 = load %struct.LLVMRuntime.41*, %struct.LLVMRuntime.41** %4, align 8
  %20 = getelementptr inbounds %struct.LLVMRuntime.41, %struct.LLVMRuntime.41* %19, i64 0, i32 14
  %21 = bitcast i8** %20 to i32**
  %22 = load i32*, i32** %21, align 8
  store i32 %18, i32* %22, align 4
  ret void
}

; Function Attrs: nounwind
define void @ext_arr_to_ndarray_matrix_c26_0_kernel_1_range_for(%struct.RuntimeContext.42* %context) local_unnamed_addr #1 {
entry:
  %0 = alloca %0, align 8
  %1 = bitcast %0* %0 to i8*
  call void @llvm.lifetime.start.p0i8(i64 56, i8* nonnull %1)
  %2 = getelementptr inbounds %0, %0* %0, i64 0, i32 1
  %3 = getelementptr inbounds %0, %0* %0, i64 0, i32 4
  %4 = getelementptr inbounds %0, %0* %0, i64 0, i32 0
  store %struct.RuntimeContext.42* %context, %struct.RuntimeContext.42** %4, align 8
  store void (%struct.RuntimeContext.42*, i8*)* null, void (%struct.RuntimeContext.42*, i8*)** %2, align 8
  store i64 1, i64* %3, align 8
  %5 = getelementptr inbounds %0, %0* %0, i64 0, i32 2
  store void (%struct.RuntimeContext.42*, i8*, i32)* @function_body, void (%struct.RuntimeContext.42*, i8*, i32)** %5, align 8
  %6 = getelementptr inbounds %0, %0* %0, i64 0, i32 3
  store void (%struct.RuntimeContext.42*, i8*)* null, void (%struct.RuntimeContext.42*, i8*)** %6, align 8
  %7 = getelementptr inbounds %0, %0* %0, i64 0, i32 5
  %8 = bitcast i32* %7 to <4 x i32>*
  store <4 x i32> <i32 0, i32 1, i32 1, i32 1>, <4 x i32>* %8, align 8
  %9 = getelementptr inbounds %struct.RuntimeContext.42, %struct.RuntimeContext.42* %context, i64 0, i32 1
  %10 = load %struct.LLVMRuntime.41*, %struct.LLVMRuntime.41** %9, align 8
  %11 = getelementptr inbounds %struct.LLVMRuntime.41, %struct.LLVMRuntime.41* %10, i64 0, i32 10
  %12 = load void (i8*, i32, i32, i8*, void (i8*, i32, i32)*)*, void (i8*, i32, i32, i8*, void (i8*, i32, i32)*)** %11, align 8
  %13 = getelementptr inbounds %struct.LLVMRuntime.41, %struct.LLVMRuntime.41* %10, i64 0, i32 9
  %14 = load i8*, i8** %13, align 8
  call void %12(i8* noundef %14, i32 noundef 1, i32 noundef 1, i8* noundef nonnull %1, void (i8*, i32, i32)* noundef nonnull @cpu_parallel_range_for_task) #1
  call void @llvm.lifetime.end.p0i8(i64 56, i8* nonnull %1)
  ret void
}

; Function Attrs: nofree nosync nounwind
define internal void @function_body(%struct.RuntimeContext.42* nocapture readonly %0, i8* nocapture readnone %1, i32 %2) #2 {
allocs:
  %3 = getelementptr inbounds %struct.RuntimeContext.42, %struct.RuntimeContext.42* %0, i64 0, i32 1
  %4 = load %struct.LLVMRuntime.41*, %struct.LLVMRuntime.41** %3, align 8
  %5 = getelementptr inbounds %struct.LLVMRuntime.41, %struct.LLVMRuntime.41* %4, i64 0, i32 14
  %6 = bitcast i8** %5 to i32**
  %7 = load i32*, i32** %6, align 8
  %8 = load i32, i32* %7, align 4
  %9 = tail call i32 @llvm.smax.i32(i32 %8, i32 512)
  %10 = mul i32 %9, %2
  %11 = add i32 %10, %9
  %12 = tail call i32 @llvm.smin.i32(i32 %8, i32 %11)
  %13 = icmp sgt i32 %12, %10
  br i1 %13, label %for_loop_body.lr.ph, label %after_for

for_loop_body.lr.ph:                              ; preds = %allocs
  %14 = bitcast %struct.RuntimeContext.42* %0 to { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }**
  %15 = load { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }*, { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }** %14, align 8
  %16 = getelementptr { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }, { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }* %15, i64 0, i32 0, i32 1
  %17 = getelementptr { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }, { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }* %15, i64 0, i32 0, i32 0, i32 1
  %18 = getelementptr { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }, { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }* %15, i64 0, i32 0, i32 0, i32 2
  %19 = getelementptr { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }, { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }* %15, i64 0, i32 1, i32 1
  %20 = getelementptr { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }, { { { i32, i32, i32 }, double* }, { { i32, i32 }, double* } }* %15, i64 0, i32 1, i32 0, i32 1
  %21 = sub i32 %12, %10
  %22 = xor i32 %10, -1
  %23 = add i32 %12, %22
  %xtraiter = and i32 %21, 3
  %lcmp.mod.not = icmp eq i32 %xtraiter, 0
  br i1 %lcmp.mod.not, label %for_loop_body.prol.loopexit, label %for_loop_body.prol.preheader

for_loop_body.prol.preheader:                     ; preds = %for_loop_body.lr.ph
  %24 = sub i32 0, %xtraiter
  br label %for_loop_body.prol

for_loop_body.prol:                               ; preds = %for_loop_body.prol.preheader, %for_loop_body.prol
  %lsr.iv = phi i32 [ %24, %for_loop_body.prol.preheader ], [ %lsr.iv.next, %for_loop_body.prol ]
  %.04.prol = phi i32 [ %89, %for_loop_body.prol ], [ %10, %for_loop_body.prol.preheader ]
  %25 = load %struct.LLVMRuntime.41*, %struct.LLVMRuntime.41** %3, align 8
  %26 = getelementptr inbounds %struct.LLVMRuntime.41, %struct.LLVMRuntime.41* %25, i64 0, i32 14
  %27 = load i8*, i8** %26, align 8
  %28 = getelementptr inbounds i8, i8* %27, i64 4
  %29 = bitcast i8* %28 to i32*
  %30 = load i32, i32* %29, align 4
  %31 = srem i32 %.04.prol, %30
  %32 = sdiv i32 %.04.prol, %30
  %33 = getelementptr inbounds i8, i8* %27, i64 8
  %34 = bitcast i8* %33 to i32*
  %35 = load i32, i32* %34, align 4
  %36 = srem i32 %32, %35
  %37 = load double*, double** %16, align 8
  %38 = load i32, i32* %17, align 4
  %39 = load i32, i32* %18, align 4
  %40 = mul i32 %38, %36
  %41 = add i32 %40, %31
  %42 = mul i32 %41, %39
  %43 = sext i32 %42 to i64
  %44 = getelementptr double, double* %37, i64 %43
  %45 = load double, double* %44, align 8
  %46 = load double*, double** %19, align 8
  %47 = load i32, i32* %20, align 4
  %48 = mul i32 %47, %36
  %49 = add i32 %48, %31
  %50 = mul i32 %49, 3
  %51 = sext i32 %50 to i64
  %52 = getelementptr double, double* %46, i64 %51
  store double %45, double* %52, align 8
  %53 = load double*, double** %16, align 8
  %54 = load i32, i32* %17, align 4
  %55 = load i32, i32* %18, align 4
  %56 = mul i32 %54, %36
  %57 = add i32 %56, %31
  %58 = mul i32 %57, %55
  %59 = add i32 %58, 1
  %60 = sext i32 %59 to i64
  %61 = getelementptr double, double* %53, i64 %60
  %62 = load double, double* %61, align 8
  %63 = load double*, double** %19, align 8
  %64 = load i32, i32* %20, align 4
  %65 = mul i32 %64, %36
  %66 = add i32 %65, %31
  %67 = mul i32 %66, 3
  %68 = add i32 %67, 1
  %69 = sext i32 %68 to i64
  %70 = getelementptr double, double* %63, i64 %69
  store double %62, double* %70, align 8
  %71 = load double*, double** %16, align 8
  %72 = load i32, i32* %17, align 4
  %73 = load i32, i32* %18, align 4
  %74 = mul i32 %72, %36
  %75 = add i32 %74, %31
  %76 = mul i32 %75, %73
  %77 = add i32 %76, 2
  %78 = sext i32 %77 to i64
  %79 = getelementptr double, double* %71, i64 %78
  %80 = load double, double* %79, align 8
  %81 = load double*, double** %19, align 8
  %82 = load i32, i32* %20, align 4
  %83 = mul i32 %82, %36
  %84 = add i32 %83, %31
  %85 = mul i32 %84, 3
  %86 = add i32 %85, 2
  %87 = sext i32 %86 to i64
  %88 = getelementptr double, double* %81, i64 %87
  store double %80, double* %88, align 8
  %89 = add i32 %.04.prol, 1
  %lsr.iv.next = add nsw i32 %lsr.iv, 1
  %prol.iter.cmp.not = icmp eq i32 %lsr.iv.next, 0
  br i1 %prol.iter.cmp.not, label %for_loop_body.prol.loopexit.loopexit, label %for_loop_body.prol, !llvm.loop !6

for_loop_body.prol.loopexit.loopexit:             ; preds = %for_loop_body.prol
  br label %for_loop_body.prol.loopexit

for_loop_body.prol.loopexit:                      ; preds = %for_loop_body.prol.loopexit.loopexit, %for_loop_body.lr.ph
  %.04.unr = phi i32 [ %10, %for_loop_body.lr.ph ], [ %89, %for_loop_body.prol.loopexit.loopexit ]
  %90 = icmp ult i32 %23, 3
  br i1 %90, label %after_for, label %for_loop_body.preheader

for_loop_body.preheader:                          ; preds = %for_loop_body.prol.loopexit
  br label %for_loop_body

for_loop_body:                                    ; preds = %for_loop_body.preheader, %for_loop_body
  %.04 = phi i32 [ %350, %for_loop_body ], [ %.04.unr, %for_loop_body.preheader ]
  %91 = load %struct.LLVMRuntime.41*, %struct.LLVMRuntime.41** %3, align 8
  %92 = getelementptr inbounds %struct.LLVMRuntime.41, %struct.LLVMRuntime.41* %91, i64 0, i32 14
  %93 = load i8*, i8** %92, align 8
  %94 = getelementptr inbounds i8, i8* %93, i64 4
  %95 = bitcast i8* %94 to i32*
  %96 = load i32, i32* %95, align 4
  %97 = srem i32 %.04, %96
  %98 = sdiv i32 %.04, %96
  %99 = getelementptr inbounds i8, i8* %93, i64 8
  %100 = bitcast i8* %99 to i32*
  %101 = load i32, i32* %100, align 4
  %102 = srem i32 %98, %101
  %103 = load double*, double** %16, align 8
  %104 = load i32, i32* %17, align 4
  %105 = load i32, i32* %18, align 4
  %106 = mul i32 %104, %102
  %107 = add i32 %106, %97
  %108 = mul i32 %107, %105
  %109 = sext i32 %108 to i64
  %110 = getelementptr double, double* %103, i64 %109
  %111 = load double, double* %110, align 8
  %112 = load double*, double** %19, align 8
  %113 = load i32, i32* %20, align 4
  %114 = mul i32 %113, %102
  %115 = add i32 %114, %97
  %116 = mul i32 %115, 3
  %117 = sext i32 %116 to i64
  %118 = getelementptr double, double* %112, i64 %117
  store double %111, double* %118, align 8
  %119 = load double*, double** %16, align 8
  %120 = load i32, i32* %17, align 4
  %121 = load i32, i32* %18, align 4
  %122 = mul i32 %120, %102
  %123 = add i32 %122, %97
  %124 = mul i32 %123, %121
  %125 = add i32 %124, 1
  %126 = sext i32 %125 to i64
  %127 = getelementptr double, double* %119, i64 %126
  %128 = load double, double* %127, align 8
  %129 = load double*, double** %19, align 8
  %130 = load i32, i32* %20, align 4
  %131 = mul i32 %130, %102
  %132 = add i32 %131, %97
  %133 = mul i32 %132, 3
  %134 = add i32 %133, 1
  %135 = sext i32 %134 to i64
  %136 = getelementptr double, double* %129, i64 %135
  store double %128, double* %136, align 8
  %137 = load double*, double** %16, align 8
  %138 = load i32, i32* %17, align 4
  %139 = load i32, i32* %18, align 4
  %140 = mul i32 %138, %102
  %141 = add i32 %140, %97
  %142 = mul i32 %141, %139
  %143 = add i32 %142, 2
  %144 = sext i32 %143 to i64
  %145 = getelementptr double, double* %137, i64 %144
  %146 = load double, double* %145, align 8
  %147 = load double*, double** %19, align 8
  %148 = load i32, i32* %20, align 4
  %149 = mul i32 %148, %102
  %150 = add i32 %149, %97
  %151 = mul i32 %150, 3
  %152 = add i32 %151, 2
  %153 = sext i32 %152 to i64
  %154 = getelementptr double, double* %147, i64 %153
  store double %146, double* %154, align 8
  %155 = load %struct.LLVMRuntime.41*, %struct.LLVMRuntime.41** %3, align 8
  %156 = getelementptr inbounds %struct.LLVMRuntime.41, %struct.LLVMRuntime.41* %155, i64 0, i32 14
  %157 = load i8*, i8** %156, align 8
  %158 = getelementptr inbounds i8, i8* %157, i64 4
  %159 = bitcast i8* %158 to i32*
  %160 = load i32, i32* %159, align 4
  %161 = add i32 %.04, 1
  %162 = srem i32 %161, %160
  %163 = sdiv i32 %161, %160
  %164 = getelementptr inbounds i8, i8* %157, i64 8
  %165 = bitcast i8* %164 to i32*
  %166 = load i32, i32* %165, align 4
  %167 = srem i32 %163, %166
  %168 = load double*, double** %16, align 8
  %169 = load i32, i32* %17, align 4
  %170 = load i32, i32* %18, align 4
  %171 = mul i32 %169, %167
  %172 = add i32 %171, %162
  %173 = mul i32 %172, %170
  %174 = sext i32 %173 to i64
  %175 = getelementptr double, double* %168, i64 %174
  %176 = load double, double* %175, align 8
  %177 = load double*, double** %19, align 8
  %178 = load i32, i32* %20, align 4
  %179 = mul i32 %178, %167
  %180 = add i32 %179, %162
  %181 = mul i32 %180, 3
  %182 = sext i32 %181 to i64
  %183 = getelementptr double, double* %177, i64 %182
  store double %176, double* %183, align 8
  %184 = load double*, double** %16, align 8
  %185 = load i32, i32* %17, align 4
  %186 = load i32, i32* %18, align 4
  %187 = mul i32 %185, %167
  %188 = add i32 %187, %162
  %189 = mul i32 %188, %186
  %190 = add i32 %189, 1
  %191 = sext i32 %190 to i64
  %192 = getelementptr double, double* %184, i64 %191
  %193 = load double, double* %192, align 8
  %194 = load double*, double** %19, align 8
  %195 = load i32, i32* %20, align 4
  %196 = mul i32 %195, %167
  %197 = add i32 %196, %162
  %198 = mul i32 %197, 3
  %199 = add i32 %198, 1
  %200 = sext i32 %199 to i64
  %201 = getelementptr double, double* %194, i64 %200
  store double %193, double* %201, align 8
  %202 = load double*, double** %16, align 8
  %203 = load i32, i32* %17, align 4
  %204 = load i32, i32* %18, align 4
  %205 = mul i32 %203, %167
  %206 = add i32 %205, %162
  %207 = mul i32 %206, %204
  %208 = add i32 %207, 2
  %209 = sext i32 %208 to i64
  %210 = getelementptr double, double* %202, i64 %209
  %211 = load double, double* %210, align 8
  %212 = load double*, double** %19, align 8
  %213 = load i32, i32* %20, align 4
  %214 = mul i32 %213, %167
  %215 = add i32 %214, %162
  %216 = mul i32 %215, 3
  %217 = add i32 %216, 2
  %218 = sext i32 %217 to i64
  %219 = getelementptr double, double* %212, i64 %218
  store double %211, double* %219, align 8
  %220 = load %struct.LLVMRuntime.41*, %struct.LLVMRuntime.41** %3, align 8
  %221 = getelementptr inbounds %struct.LLVMRuntime.41, %struct.LLVMRuntime.41* %220, i64 0, i32 14
  %222 = load i8*, i8** %221, align 8
  %223 = getelementptr inbounds i8, i8* %222, i64 4
  %224 = bitcast i8* %223 to i32*
  %225 = load i32, i32* %224, align 4
  %226 = add i32 %161, 1
  %227 = srem i32 %226, %225
  %228 = sdiv i32 %226, %225
  %229 = getelementptr inbounds i8, i8* %222, i64 8
  %230 = bitcast i8* %229 to i32*
  %231 = load i32, i32* %230, align 4
  %232 = srem i32 %228, %231
  %233 = load double*, double** %16, align 8
  %234 = load i32, i32* %17, align 4
  %235 = load i32, i32* %18, align 4
  %236 = mul i32 %234, %232
  %237 = add i32 %236, %227
  %238 = mul i32 %237, %235
  %239 = sext i32 %238 to i64
  %240 = getelementptr double, double* %233, i64 %239
  %241 = load double, double* %240, align 8
  %242 = load double*, double** %19, align 8
  %243 = load i32, i32* %20, align 4
  %244 = mul i32 %243, %232
  %245 = add i32 %244, %227
  %246 = mul i32 %245, 3
  %247 = sext i32 %246 to i64
  %248 = getelementptr double, double* %242, i64 %247
  store double %241, double* %248, align 8
  %249 = load double*, double** %16, align 8
  %250 = load i32, i32* %17, align 4
  %251 = load i32, i32* %18, align 4
  %252 = mul i32 %250, %232
  %253 = add i32 %252, %227
  %254 = mul i32 %253, %251
  %255 = add i32 %254, 1
  %256 = sext i32 %255 to i64
  %257 = getelementptr double, double* %249, i64 %256
  %258 = load double, double* %257, align 8
  %259 = load double*, double** %19, align 8
  %260 = load i32, i32* %20, align 4
  %261 = mul i32 %260, %232
  %262 = add i32 %261, %227
  %263 = mul i32 %262, 3
  %264 = add i32 %263, 1
  %265 = sext i32 %264 to i64
  %266 = getelementptr double, double* %259, i64 %265
  store double %258, double* %266, align 8
  %267 = load double*, double** %16, align 8
  %268 = load i32, i32* %17, align 4
  %269 = load i32, i32* %18, align 4
  %270 = mul i32 %268, %232
  %271 = add i32 %270, %227
  %272 = mul i32 %271, %269
  %273 = add i32 %272, 2
  %274 = sext i32 %273 to i64
  %275 = getelementptr double, double* %267, i64 %274
  %276 = load double, double* %275, align 8
  %277 = load double*, double** %19, align 8
  %278 = load i32, i32* %20, align 4
  %279 = mul i32 %278, %232
  %280 = add i32 %279, %227
  %281 = mul i32 %280, 3
  %282 = add i32 %281, 2
  %283 = sext i32 %282 to i64
  %284 = getelementptr double, double* %277, i64 %283
  store double %276, double* %284, align 8
  %285 = load %struct.LLVMRuntime.41*, %struct.LLVMRuntime.41** %3, align 8
  %286 = getelementptr inbounds %struct.LLVMRuntime.41, %struct.LLVMRuntime.41* %285, i64 0, i32 14
  %287 = load i8*, i8** %286, align 8
  %288 = getelementptr inbounds i8, i8* %287, i64 4
  %289 = bitcast i8* %288 to i32*
  %290 = load i32, i32* %289, align 4
  %291 = add i32 %226, 1
  %292 = srem i32 %291, %290
  %293 = sdiv i32 %291, %290
  %294 = getelementptr inbounds i8, i8* %287, i64 8
  %295 = bitcast i8* %294 to i32*
  %296 = load i32, i32* %295, align 4
  %297 = srem i32 %293, %296
  %298 = load double*, double** %16, align 8
  %299 = load i32, i32* %17, align 4
  %300 = load i32, i32* %18, align 4
  %301 = mul i32 %299, %297
  %302 = add i32 %301, %292
  %303 = mul i32 %302, %300
  %304 = sext i32 %303 to i64
  %305 = getelementptr double, double* %298, i64 %304
  %306 = load double, double* %305, align 8
  %307 = load double*, double** %19, align 8
  %308 = load i32, i32* %20, align 4
  %309 = mul i32 %308, %297
  %310 = add i32 %309, %292
  %311 = mul i32 %310, 3
  %312 = sext i32 %311 to i64
  %313 = getelementptr double, double* %307, i64 %312
  store double %306, double* %313, align 8
  %314 = load double*, double** %16, align 8
  %315 = load i32, i32* %17, align 4
  %316 = load i32, i32* %18, align 4
  %317 = mul i32 %315, %297
  %318 = add i32 %317, %292
  %319 = mul i32 %318, %316
  %320 = add i32 %319, 1
  %321 = sext i32 %320 to i64
  %322 = getelementptr double, double* %314, i64 %321
  %323 = load double, double* %322, align 8
  %324 = load double*, double** %19, align 8
  %325 = load i32, i32* %20, align 4
  %326 = mul i32 %325, %297
  %327 = add i32 %326, %292
  %328 = mul i32 %327, 3
  %329 = add i32 %328, 1
  %330 = sext i32 %329 to i64
  %331 = getelementptr double, double* %324, i64 %330
  store double %323, double* %331, align 8
  %332 = load double*, double** %16, align 8
  %333 = load i32, i32* %17, align 4
  %334 = load i32, i32* %18, align 4
  %335 = mul i32 %333, %297
  %336 = add i32 %335, %292
  %337 = mul i32 %336, %334
  %338 = add i32 %337, 2
  %339 = sext i32 %338 to i64
  %340 = getelementptr double, double* %332, i64 %339
  %341 = load double, double* %340, align 8
  %342 = load double*, double** %19, align 8
  %343 = load i32, i32* %20, align 4
  %344 = mul i32 %343, %297
  %345 = add i32 %344, %292
  %346 = mul i32 %345, 3
  %347 = add i32 %346, 2
  %348 = sext i32 %347 to i64
  %349 = getelementptr double, double* %342, i64 %348
  store double %341, double* %349, align 8
  %350 = add i32 %291, 1
  %exitcond.not.3 = icmp eq i32 %350, %12
  br i1 %exitcond.not.3, label %after_for.loopexit, label %for_loop_body

after_for.loopexit:                               ; preds = %for_loop_body
  br label %after_for

after_for:                                        ; preds = %after_for.loopexit, %for_loop_body.prol.loopexit, %allocs
  ret void
}

; Function Attrs: alwaysinline mustprogress nounwind uwtable
define internal void @cpu_parallel_range_for_task(i8* nocapture noundef readonly %0, i32 noundef %1, i32 noundef %2) #3 {
  %4 = alloca %struct.RuntimeContext.42, align 8
  %.sroa.0.0..sroa_cast = bitcast i8* %0 to %struct.RuntimeContext.42**
  %.sroa.0.0.copyload = load %struct.RuntimeContext.42*, %struct.RuntimeContext.42** %.sroa.0.0..sroa_cast, align 8
  %.sroa.4.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 8
  %.sroa.4.0..sroa_cast = bitcast i8* %.sroa.4.0..sroa_idx to void (%struct.RuntimeContext.42*, i8*)**
  %.sroa.4.0.copyload = load void (%struct.RuntimeContext.42*, i8*)*, void (%struct.RuntimeContext.42*, i8*)** %.sroa.4.0..sroa_cast, align 8
  %.sroa.5.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 16
  %.sroa.5.0..sroa_cast = bitcast i8* %.sroa.5.0..sroa_idx to void (%struct.RuntimeContext.42*, i8*, i32)**
  %.sroa.5.0.copyload = load void (%struct.RuntimeContext.42*, i8*, i32)*, void (%struct.RuntimeContext.42*, i8*, i32)** %.sroa.5.0..sroa_cast, align 8
  %.sroa.7.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 24
  %.sroa.7.0..sroa_cast = bitcast i8* %.sroa.7.0..sroa_idx to void (%struct.RuntimeContext.42*, i8*)**
  %.sroa.7.0.copyload = load void (%struct.RuntimeContext.42*, i8*)*, void (%struct.RuntimeContext.42*, i8*)** %.sroa.7.0..sroa_cast, align 8
  %.sroa.8.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 32
  %.sroa.8.0..sroa_cast = bitcast i8* %.sroa.8.0..sroa_idx to i64*
  %.sroa.8.0.copyload = load i64, i64* %.sroa.8.0..sroa_cast, align 8
  %.sroa.9.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 40
  %.sroa.9.0..sroa_cast = bitcast i8* %.sroa.9.0..sroa_idx to i32*
  %.sroa.9.0.copyload = load i32, i32* %.sroa.9.0..sroa_cast, align 8
  %.sroa.12.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 44
  %.sroa.12.0..sroa_cast = bitcast i8* %.sroa.12.0..sroa_idx to i32*
  %.sroa.12.0.copyload = load i32, i32* %.sroa.12.0..sroa_cast, align 4
  %.sroa.15.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 48
  %.sroa.15.0..sroa_cast = bitcast i8* %.sroa.15.0..sroa_idx to i32*
  %.sroa.15.0.copyload = load i32, i32* %.sroa.15.0..sroa_cast, align 8
  %.sroa.17.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 52
  %.sroa.17.0..sroa_cast = bitcast i8* %.sroa.17.0..sroa_idx to i32*
  %.sroa.17.0.copyload = load i32, i32* %.sroa.17.0..sroa_cast, align 4
  %5 = alloca i8, i64 %.sroa.8.0.copyload, align 8
  %.not = icmp eq void (%struct.RuntimeContext.42*, i8*)* %.sroa.4.0.copyload, null
  br i1 %.not, label %7, label %6

6:                                                ; preds = %3
  call void %.sroa.4.0.copyload(%struct.RuntimeContext.42* noundef %.sroa.0.0.copyload, i8* noundef nonnull %5) #1
  br label %7

7:                                                ; preds = %6, %3
  %8 = bitcast %struct.RuntimeContext.42* %.sroa.0.0.copyload to i8*
  %9 = bitcast %struct.RuntimeContext.42* %4 to i8*
  call void @llvm.memcpy.p0i8.p0i8.i64(i8* noundef nonnull align 8 dereferenceable(32) %9, i8* noundef nonnull align 8 dereferenceable(32) %8, i64 32, i1 false)
  %10 = getelementptr inbounds %struct.RuntimeContext.42, %struct.RuntimeContext.42* %4, i64 0, i32 2
  store i32 %1, i32* %10, align 8
  switch i32 %.sroa.17.0.copyload, label %.loopexit [
    i32 1, label %11
    i32 -1, label %19
  ]

11:                                               ; preds = %7
  %12 = mul nsw i32 %.sroa.15.0.copyload, %2
  %13 = add nsw i32 %12, %.sroa.9.0.copyload
  %14 = add nsw i32 %13, %.sroa.15.0.copyload
  %15 = call i32 @llvm.smin.i32(i32 %.sroa.12.0.copyload, i32 %14)
  %16 = icmp slt i32 %13, %15
  br i1 %16, label %.lr.ph.preheader, label %.loopexit

.lr.ph.preheader:                                 ; preds = %11
  br label %.lr.ph

.lr.ph:                                           ; preds = %.lr.ph.preheader, %.lr.ph
  %.02039 = phi i32 [ %17, %.lr.ph ], [ %13, %.lr.ph.preheader ]
  call void %.sroa.5.0.copyload(%struct.RuntimeContext.42* noundef nonnull %4, i8* noundef nonnull %5, i32 noundef %.02039) #1
  %17 = add nsw i32 %.02039, 1
  %18 = icmp slt i32 %17, %15
  br i1 %18, label %.lr.ph, label %.loopexit.loopexit, !llvm.loop !8

19:                                               ; preds = %7
  %20 = mul nsw i32 %.sroa.15.0.copyload, %2
  %21 = sub nsw i32 %.sroa.12.0.copyload, %20
  %22 = mul nsw i32 %21, %.sroa.15.0.copyload
  %23 = call i32 @llvm.smax.i32(i32 %.sroa.9.0.copyload, i32 %22)
  %.not25.not40 = icmp sgt i32 %21, %23
  br i1 %.not25.not40, label %.lr.ph42.preheader, label %.loopexit

.lr.ph42.preheader:                               ; preds = %19
  br label %.lr.ph42

.lr.ph42:                                         ; preds = %.lr.ph42.preheader, %.lr.ph42
  %.0.in41 = phi i32 [ %.0, %.lr.ph42 ], [ %21, %.lr.ph42.preheader ]
  %.0 = add nsw i32 %.0.in41, -1
  call void %.sroa.5.0.copyload(%struct.RuntimeContext.42* noundef nonnull %4, i8* noundef nonnull %5, i32 noundef %.0) #1
  %.not25.not = icmp sgt i32 %.0, %23
  br i1 %.not25.not, label %.lr.ph42, label %.loopexit.loopexit47, !llvm.loop !10

.loopexit.loopexit:                               ; preds = %.lr.ph
  br label %.loopexit

.loopexit.loopexit47:                             ; preds = %.lr.ph42
  br label %.loopexit

.loopexit:                                        ; preds = %.loopexit.loopexit47, %.loopexit.loopexit, %19, %11, %7
  %.not24 = icmp eq void (%struct.RuntimeContext.42*, i8*)* %.sroa.7.0.copyload, null
  br i1 %.not24, label %25, label %24

24:                                               ; preds = %.loopexit
  call void %.sroa.7.0.copyload(%struct.RuntimeContext.42* noundef %.sroa.0.0.copyload, i8* noundef nonnull %5) #1
  br label %25

25:                                               ; preds = %24, %.loopexit
  ret void
}

; Function Attrs: argmemonly mustprogress nocallback nofree nounwind willreturn
declare void @llvm.memcpy.p0i8.p0i8.i64(i8* noalias nocapture writeonly, i8* noalias nocapture readonly, i64, i1 immarg) #4

; Function Attrs: mustprogress nocallback nofree nosync nounwind readnone speculatable willreturn
declare i32 @llvm.smin.i32(i32, i32) #5

; Function Attrs: mustprogress nocallback nofree nosync nounwind readnone speculatable willreturn
declare i32 @llvm.smax.i32(i32, i32) #5

; Function Attrs: argmemonly nocallback nofree nosync nounwind willreturn
declare void @llvm.lifetime.start.p0i8(i64 immarg, i8* nocapture) #6

; Function Attrs: argmemonly nocallback nofree nosync nounwind willreturn
declare void @llvm.lifetime.end.p0i8(i64 immarg, i8* nocapture) #6

attributes #0 = { mustprogress nofree norecurse nosync nounwind willreturn }
attributes #1 = { nounwind }
attributes #2 = { nofree nosync nounwind }
attributes #3 = { alwaysinline mustprogress nounwind uwtable "frame-pointer"="all" "min-legal-vector-width"="0" "no-trapping-math"="true" "stack-protector-buffer-size"="8" "target-cpu"="x86-64" "target-features"="+cx8,+fxsr,+mmx,+sse,+sse2,+x87" "tune-cpu"="generic" }
attributes #4 = { argmemonly mustprogress nocallback nofree nounwind willreturn }
attributes #5 = { mustprogress nocallback nofree nosync nounwind readnone speculatable willreturn }
attributes #6 = { argmemonly nocallback nofree nosync nounwind willreturn }

!llvm.ident = !{!0}
!llvm.module.flags = !{!1, !2, !3, !4, !5}

!0 = !{!"Ubuntu clang version 14.0.6"}
!1 = !{i32 1, !"wchar_size", i32 4}
!2 = !{i32 7, !"PIC Level", i32 2}
!3 = !{i32 7, !"PIE Level", i32 2}
!4 = !{i32 7, !"uwtable", i32 1}
!5 = !{i32 7, !"frame-pointer", i32 2}
!6 = distinct !{!6, !7}
!7 = !{!"llvm.loop.unroll.disable"}
!8 = distinct !{!8, !9}
!9 = !{!"llvm.loop.mustprogress"}
!10 = distinct !{!10, !9}
