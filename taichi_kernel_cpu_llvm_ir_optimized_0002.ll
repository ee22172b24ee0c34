; ModuleID = 'kernel'
source_filename = "kernel"
target datalayout = "e-m:e-p270:32:32-p271:32:32-p272:64:64-i64:64-f80:128-n8:16:32:64-S128"
target triple = "x86_64-pc-linux-gnu"

%0 = type { %struct.RuntimeContext.28*, void (%struct.RuntimeContext.28*, i8*)*, void (%struct.RuntimeContext.28*, i8*, i32)*, void (%struct.RuntimeContext.28*, i8*)*, i64, i32, i32, i32, i32 }
%struct.RuntimeContext.28 = type { i8*, %struct.LLVMRuntime.27*, i32, i64* }
%struct.LLVMRuntime.27 = type { %struct.PreallocatedMemoryChunk.22, %struct.PreallocatedMemoryChunk.22, i8* (i8*, i64, i64)*, void (i8*)*, void (i8*, ...)*, i32 (i8*, i64, i8*, %struct.__va_list_tag.23*)*, i8*, [512 x i8*], [512 x i64], i8*, void (i8*, i32, i32, i8*, void (i8*, i32, i32)*)*, [1024 x %struct.ListManager.24*], [1024 x %struct.NodeManager.25*], [1024 x i8*], i8*, %struct.RandState.26*, i8*, void (i8*, i8*)*, void (i8*)*, [2048 x i8], [32 x i64], i32, i64, i8*, i32, i32, i64 }
%struct.PreallocatedMemoryChunk.22 = type { i8*, i8*, i64 }
%struct.__va_list_tag.23 = type { i32, i32, i8*, i8* }
%struct.ListManager.24 = type { [131072 x i8*], i64, i64, i32, i32, i32, %struct.LLVMRuntime.27* }
%struct.NodeManager.25 = type <{ %struct.LLVMRuntime.27*, i32, i32, i32, i32, %struct.ListManager.24*, %struct.ListManager.24*, %struct.ListManager.24*, i32, [4 x i8] }>
%struct.RandState.26 = type { i32, i32, i32, i32, i32 }

; Function Attrs: mustprogress nofree norecurse nosync nounwind willreturn
define void @ext_arr_to_ndarray_c24_2_kernel_0_serial(%struct.RuntimeContext.28* nocapture readonly %context) local_unnamed_addr #0 {
entry:
  %0 = bitcast %struct.RuntimeContext.28* %context to { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }**
  %1 = load { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }*, { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }** %0, align 8
  %2 = getelementptr { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }, { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }* %1, i64 0, i32 1, i32 0, i32 0
  %3 = load i32, i32* %2, align 4
  %4 = getelementptr inbounds %struct.RuntimeContext.28, %struct.RuntimeContext.28* %context, i64 0, i32 1
  %5 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %4, align 8
  %6 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %5, i64 0, i32 14
  %7 = load i8*, i8** %6, align 8
  %8 = getelementptr inbounds i8, i8* %7, i64 8
  %9 = bitcast i8* %8 to i32*
  store i32 %3, i32* %9, align 4
  %10 = load { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }*, { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }** %0, align 8
  %11 = getelementptr { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }, { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }* %10, i64 0, i32 1, i32 0, i32 1
  %12 = load i32, i32* %11, align 4
  %13 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %4, align 8
  %14 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %13, i64 0, i32 14
  %15 = load i8*, i8** %14, align 8
  %16 = getelementptr inbounds i8, i8* %15, i64 4
  %17 = bitcast i8* %16 to i32*
  store i32 %12, i32* %17, align 4
  %18 = mul i32 %12, %3
  %19 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %4, align 8
  %20 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %19, i64 0, i32 14
  %21 = bitcast i8** %20 to i32**
  %22 = load i32*, i32** %21, align 8
  store i32 %18, i32* %22, align 4
  ret void
}

; Function Attrs: nounwind
define void @ext_arr_to_ndarray_c24_2_kernel_1_range_for(%struct.RuntimeContext.28* %context) local_unnamed_addr #1 {
entry:
  %0 = alloca %0, align 8
  %1 = bitcast %0* %0 to i8*
  call void @llvm.lifetime.start.p0i8(i64 56, i8* nonnull %1)
  %2 = getelementptr inbounds %0, %0* %0, i64 0, i32 1
  %3 = getelementptr inbounds %0, %0* %0, i64 0, i32 4
  %4 = getelementptr inbounds %0, %0* %0, i64 0, i32 0
  store %struct.RuntimeContext.28* %context, %struct.RuntimeContext.28** %4, align 8
  store void (%struct.RuntimeContext.28*, i8*)* null, void (%struct.RuntimeContext.28*, i8*)** %2, align 8
  store i64 1, i64* %3, align 8
  %5 = getelementptr inbounds %0, %0* %0, i64 0, i32 2
  store void (%struct.RuntimeContext.28*, i8*, i32)* @function_body, void (%struct.RuntimeContext.28*, i8*, i32)** %5, align 8
  %6 = getelementptr inbounds %0, %0* %0, i64 0, i32 3
  store void (%struct.RuntimeContext.28*, i8*)* null, void (%struct.RuntimeContext.28*, i8*)** %6, align 8
  %7 = getelementptr inbounds %0, %0* %0, i64 0, i32 5
  %8 = bitcast i32* %7 to <4 x i32>*
  store <4 x i32> <i32 0, i32 1, i32 1, i32 1>, <4 x i32>* %8, align 8
  %9 = getelementptr inbounds %struct.RuntimeContext.28, %struct.RuntimeContext.28* %context, i64 0, i32 1
  %10 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %9, align 8
  %11 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %10, i64 0, i32 10
  %12 = load void (i8*, i32, i32, i8*, void (i8*, i32, i32)*)*, void (i8*, i32, i32, i8*, void (i8*, i32, i32)*)** %11, align 8
  %13 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %10, i64 0, i32 9
  %14 = load i8*, i8** %13, align 8
  call void %12(i8* noundef %14, i32 noundef 1, i32 noundef 1, i8* noundef nonnull %1, void (i8*, i32, i32)* noundef nonnull @cpu_parallel_range_for_task) #1
  call void @llvm.lifetime.end.p0i8(i64 56, i8* nonnull %1)
  ret void
}

; Function Attrs: nofree nosync nounwind
define internal void @function_body(%struct.RuntimeContext.28* nocapture readonly %0, i8* nocapture readnone %1, i32 %2) #2 {
allocs:
  %3 = getelementptr inbounds %struct.RuntimeContext.28, %struct.RuntimeContext.28* %0, i64 0, i32 1
  %4 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %3, align 8
  %5 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %4, i64 0, i32 14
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
  %14 = bitcast %struct.RuntimeContext.28* %0 to { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }**
  %15 = load { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }*, { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }** %14, align 8
  %16 = getelementptr { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }, { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }* %15, i64 0, i32 0, i32 1
  %17 = getelementptr { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }, { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }* %15, i64 0, i32 0, i32 0, i32 1
  %18 = getelementptr { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }, { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }* %15, i64 0, i32 1, i32 1
  %19 = getelementptr { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }, { { { i32, i32 }, i32* }, { { i32, i32 }, i32* } }* %15, i64 0, i32 1, i32 0, i32 1
  %20 = sub i32 %12, %10
  %21 = xor i32 %10, -1
  %22 = add i32 %12, %21
  %xtraiter = and i32 %20, 7
  %lcmp.mod.not = icmp eq i32 %xtraiter, 0
  br i1 %lcmp.mod.not, label %for_loop_body.prol.loopexit, label %for_loop_body.prol.preheader

for_loop_body.prol.preheader:                     ; preds = %for_loop_body.lr.ph
  %23 = sub i32 0, %xtraiter
  br label %for_loop_body.prol

for_loop_body.prol:                               ; preds = %for_loop_body.prol.preheader, %for_loop_body.prol
  %lsr.iv = phi i32 [ %23, %for_loop_body.prol.preheader ], [ %lsr.iv.next, %for_loop_body.prol ]
  %.04.prol = phi i32 [ %49, %for_loop_body.prol ], [ %10, %for_loop_body.prol.preheader ]
  %24 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %3, align 8
  %25 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %24, i64 0, i32 14
  %26 = load i8*, i8** %25, align 8
  %27 = getelementptr inbounds i8, i8* %26, i64 4
  %28 = bitcast i8* %27 to i32*
  %29 = load i32, i32* %28, align 4
  %30 = srem i32 %.04.prol, %29
  %31 = sdiv i32 %.04.prol, %29
  %32 = getelementptr inbounds i8, i8* %26, i64 8
  %33 = bitcast i8* %32 to i32*
  %34 = load i32, i32* %33, align 4
  %35 = srem i32 %31, %34
  %36 = load i32*, i32** %16, align 8
  %37 = load i32, i32* %17, align 4
  %38 = mul i32 %37, %35
  %39 = add i32 %38, %30
  %40 = sext i32 %39 to i64
  %41 = getelementptr i32, i32* %36, i64 %40
  %42 = load i32, i32* %41, align 4
  %43 = load i32*, i32** %18, align 8
  %44 = load i32, i32* %19, align 4
  %45 = mul i32 %44, %35
  %46 = add i32 %45, %30
  %47 = sext i32 %46 to i64
  %48 = getelementptr i32, i32* %43, i64 %47
  store i32 %42, i32* %48, align 4
  %49 = add i32 %.04.prol, 1
  %lsr.iv.next = add nsw i32 %lsr.iv, 1
  %prol.iter.cmp.not = icmp eq i32 %lsr.iv.next, 0
  br i1 %prol.iter.cmp.not, label %for_loop_body.prol.loopexit.loopexit, label %for_loop_body.prol, !llvm.loop !6

for_loop_body.prol.loopexit.loopexit:             ; preds = %for_loop_body.prol
  br label %for_loop_body.prol.loopexit

for_loop_body.prol.loopexit:                      ; preds = %for_loop_body.prol.loopexit.loopexit, %for_loop_body.lr.ph
  %.04.unr = phi i32 [ %10, %for_loop_body.lr.ph ], [ %49, %for_loop_body.prol.loopexit.loopexit ]
  %50 = icmp ult i32 %22, 7
  br i1 %50, label %after_for, label %for_loop_body.preheader

for_loop_body.preheader:                          ; preds = %for_loop_body.prol.loopexit
  br label %for_loop_body

for_loop_body:                                    ; preds = %for_loop_body.preheader, %for_loop_body
  %.04 = phi i32 [ %258, %for_loop_body ], [ %.04.unr, %for_loop_body.preheader ]
  %51 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %3, align 8
  %52 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %51, i64 0, i32 14
  %53 = load i8*, i8** %52, align 8
  %54 = getelementptr inbounds i8, i8* %53, i64 4
  %55 = bitcast i8* %54 to i32*
  %56 = load i32, i32* %55, align 4
  %57 = srem i32 %.04, %56
  %58 = sdiv i32 %.04, %56
  %59 = getelementptr inbounds i8, i8* %53, i64 8
  %60 = bitcast i8* %59 to i32*
  %61 = load i32, i32* %60, align 4
  %62 = srem i32 %58, %61
  %63 = load i32*, i32** %16, align 8
  %64 = load i32, i32* %17, align 4
  %65 = mul i32 %64, %62
  %66 = add i32 %65, %57
  %67 = sext i32 %66 to i64
  %68 = getelementptr i32, i32* %63, i64 %67
  %69 = load i32, i32* %68, align 4
  %70 = load i32*, i32** %18, align 8
  %71 = load i32, i32* %19, align 4
  %72 = mul i32 %71, %62
  %73 = add i32 %72, %57
  %74 = sext i32 %73 to i64
  %75 = getelementptr i32, i32* %70, i64 %74
  store i32 %69, i32* %75, align 4
  %76 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %3, align 8
  %77 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %76, i64 0, i32 14
  %78 = load i8*, i8** %77, align 8
  %79 = getelementptr inbounds i8, i8* %78, i64 4
  %80 = bitcast i8* %79 to i32*
  %81 = load i32, i32* %80, align 4
  %82 = add i32 %.04, 1
  %83 = srem i32 %82, %81
  %84 = sdiv i32 %82, %81
  %85 = getelementptr inbounds i8, i8* %78, i64 8
  %86 = bitcast i8* %85 to i32*
  %87 = load i32, i32* %86, align 4
  %88 = srem i32 %84, %87
  %89 = load i32*, i32** %16, align 8
  %90 = load i32, i32* %17, align 4
  %91 = mul i32 %90, %88
  %92 = add i32 %91, %83
  %93 = sext i32 %92 to i64
  %94 = getelementptr i32, i32* %89, i64 %93
  %95 = load i32, i32* %94, align 4
  %96 = load i32*, i32** %18, align 8
  %97 = load i32, i32* %19, align 4
  %98 = mul i32 %97, %88
  %99 = add i32 %98, %83
  %100 = sext i32 %99 to i64
  %101 = getelementptr i32, i32* %96, i64 %100
  store i32 %95, i32* %101, align 4
  %102 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %3, align 8
  %103 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %102, i64 0, i32 14
  %104 = load i8*, i8** %103, align 8
  %105 = getelementptr inbounds i8, i8* %104, i64 4
  %106 = bitcast i8* %105 to i32*
  %107 = load i32, i32* %106, align 4
  %108 = add i32 %82, 1
  %109 = srem i32 %108, %107
  %110 = sdiv i32 %108, %107
  %111 = getelementptr inbounds i8, i8* %104, i64 8
  %112 = bitcast i8* %111 to i32*
  %113 = load i32, i32* %112, align 4
  %114 = srem i32 %110, %113
  %115 = load i32*, i32** %16, align 8
  %116 = load i32, i32* %17, align 4
  %117 = mul i32 %116, %114
  %118 = add i32 %117, %109
  %119 = sext i32 %118 to i64
  %120 = getelementptr i32, i32* %115, i64 %119
  %121 = load i32, i32* %120, align 4
  %122 = load i32*, i32** %18, align 8
  %123 = load i32, i32* %19, align 4
  %124 = mul i32 %123, %114
  %125 = add i32 %124, %109
  %126 = sext i32 %125 to i64
  %127 = getelementptr i32, i32* %122, i64 %126
  store i32 %121, i32* %127, align 4
  %128 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %3, align 8
  %129 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %128, i64 0, i32 14
  %130 = load i8*, i8** %129, align 8
  %131 = getelementptr inbounds i8, i8* %130, i64 4
  %132 = bitcast i8* %131 to i32*
  %133 = load i32, i32* %132, align 4
  %134 = add i32 %108, 1
  %135 = srem i32 %134, %133
  %136 = sdiv i32 %134, %133
  %137 = getelementptr inbounds i8, i8* %130, i64 8
  %138 = bitcast i8* %137 to i32*
  %139 = load i32, i32* %138, align 4
  %140 = srem i32 %136, %139
  %141 = load i32*, i32** %16, align 8
  %142 = load i32, i32* %17, align 4
  %143 = mul i32 %142, %140
  %144 = add i32 %143, %135
  %145 = sext i32 %144 to i64
  %146 = getelementptr i32, i32* %141, i64 %145
  %147 = load i32, i32* %146, align 4
  %148 = load i32*, i32** %18, align 8
  %149 = load i32, i32* %19, align 4
  %150 = mul i32 %149, %140
  %151 = add i32 %150, %135
  %152 = sext i32 %151 to i64
  %153 = getelementptr i32, i32* %148, i64 %152
  store i32 %147, i32* %153, align 4
  %154 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %3, align 8
  %155 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %154, i64 0, i32 14
  %156 = load i8*, i8** %155, align 8
  %157 = getelementptr inbounds i8, i8* %156, i64 4
  %158 = bitcast i8* %157 to i32*
  %159 = load i32, i32* %158, align 4
  %160 = add i32 %134, 1
  %161 = srem i32 %160, %159
  %162 = sdiv i32 %160, %159
  %163 = getelementptr inbounds i8, i8* %156, i64 8
  %164 = bitcast i8* %163 to i32*
  %165 = load i32, i32* %164, align 4
  %166 = srem i32 %162, %165
  %167 = load i32*, i32** %16, align 8
  %168 = load i32, i32* %17, align 4
  %169 = mul i32 %168, %166
  %170 = add i32 %169, %161
  %171 = sext i32 %170 to i64
  %172 = getelementptr i32, i32* %167, i64 %171
  %173 = load i32, i32* %172, align 4
  %174 = load i32*, i32** %18, align 8
  %175 = load i32, i32* %19, align 4
  %176 = mul i32 %175, %166
  %177 = add i32 %176, %161
  %178 = sext i32 %177 to i64
  %179 = getelementptr i32, i32* %174, i64 %178
  store i32 %173, i32* %179, align 4
  %180 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %3, align 8
  %181 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %180, i64 0, i32 14
  %182 = load i8*, i8** %181, align 8
  %183 = getelementptr inbounds i8, i8* %182, i64 4
  %184 = bitcast i8* %183 to i32*
  %185 = load i32, i32* %184, align 4
  %186 = add i32 %160, 1
  %187 = srem i32 %186, %185
  %188 = sdiv i32 %186, %185
  %189 = getelementptr inbounds i8, i8* %182, i64 8
  %190 = bitcast i8* %189 to i32*
  %191 = load i32, i32* %190, align 4
  %192 = srem i32 %188, %191
  %193 = load i32*, i32** %16, align 8
  %194 = load i32, i32* %17, align 4
  %195 = mul i32 %194, %192
  %196 = add i32 %195, %187
  %197 = sext i32 %196 to i64
  %198 = getelementptr i32, i32* %193, i64 %197
  %199 = load i32, i32* %198, align 4
  %200 = load i32*, i32** %18, align 8
  %201 = load i32, i32* %19, align 4
  %202 = mul i32 %201, %192
  %203 = add i32 %202, %187
  %204 = sext i32 %203 to i64
  %205 = getelementptr i32, i32* %200, i64 %204
  store i32 %199, i32* %205, align 4
  %206 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %3, align 8
  %207 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %206, i64 0, i32 14
  %208 = load i8*, i8** %207, align 8
  %209 = getelementptr inbounds i8, i8* %208, i64 4
  %210 = bitcast i8* %209 to i32*
  %211 = load i32, i32* %210, align 4
  %212 = add i32 %186, 1
  %213 = srem i32 %212, %211
  %214 = sdiv i32 %212, %211
  %215 = getelementptr inbounds i8, i8* %208, i64 8
  %216 = bitcast i8* %215 to i32*
  %217 = load i32, i32* %216, align 4
  %218 = srem i32 %214, %217
  %219 = load i32*, i32** %16, align 8
  %220 = load i32, i32* %17, align 4
  %221 = mul i32 %220, %218
  %222 = add i32 %221, %213
  %223 = sext i32 %222 to i64
  %224 = getelementptr i32, i32* %219, i64 %223
  %225 = load i32, i32* %224, align 4
  %226 = load i32*, i32** %18, align 8
  %227 = load i32, i32* %19, align 4
  %228 = mul i32 %227, %218
  %229 = add i32 %228, %213
  %230 = sext i32 %229 to i64
  %231 = getelementptr i32, i32* %226, i64 %230
  store i32 %225, i32* %231, align 4
  %232 = load %struct.LLVMRuntime.27*, %struct.LLVMRuntime.27** %3, align 8
  %233 = getelementptr inbounds %struct.LLVMRuntime.27, %struct.LLVMRuntime.27* %232, i64 0, i32 14
  %234 = load i8*, i8** %233, align 8
  %235 = getelementptr inbounds i8, i8* %234, i64 4
  %236 = bitcast i8* %235 to i32*
  %237 = load i32, i32* %236, align 4
  %238 = add i32 %212, 1
  %239 = srem i32 %238, %237
  %240 = sdiv i32 %238, %237
  %241 = getelementptr inbounds i8, i8* %234, i64 8
  %242 = bitcast i8* %241 to i32*
  %243 = load i32, i32* %242, align 4
  %244 = srem i32 %240, %243
  %245 = load i32*, i32** %16, align 8
  %246 = load i32, i32* %17, align 4
  %247 = mul i32 %246, %244
  %248 = add i32 %247, %239
  %249 = sext i32 %248 to i64
  %250 = getelementptr i32, i32* %245, i64 %249
  %251 = load i32, i32* %250, align 4
  %252 = load i32*, i32** %18, align 8
  %253 = load i32, i32* %19, align 4
  %254 = mul i32 %253, %244
  %255 = add i32 %254, %239
  %256 = sext i32 %255 to i64
  %257 = getelementptr i32, i32* %252, i64 %256
  store i32 %251, i32* %257, align 4
  %258 = add i32 %238, 1
  %exitcond.not.7 = icmp eq i32 %258, %12
  br i1 %exitcond.not.7, label %after_for.loopexit, label %for_loop_body

after_for.loopexit:                               ; preds = %for_loop_body
  br label %after_for

after_for:                                        ; preds = %after_for.loopexit, %for_loop_body.prol.loopexit, %allocs
  ret void
}

; Function Attrs: alwaysinline mustprogress nounwind uwtable
define internal void @cpu_parallel_range_for_task(i8* nocapture noundef readonly %0, i32 noundef %1, i32 noundef %2) #3 {
  %4 = alloca %struct.RuntimeContext.28, align 8
  %.sroa.0.0..sroa_cast = bitcast i8* %0 to %struct.RuntimeContext.28**
  %.sroa.0.0.copyload = load %struct.RuntimeContext.28*, %struct.RuntimeContext.28** %.sroa.0.0..sroa_cast, align 8
  %.sroa.4.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 8
  %.sroa.4.0..sroa_cast = bitcast i8* %.sroa.4.0..sroa_idx to void (%struct.RuntimeContext.28*, i8*)**
  %.sroa.4.0.copyload = load void (%struct.RuntimeContext.28*, i8*)*, void (%struct.RuntimeContext.28*, i8*)** %.sroa.4.0..sroa_cast, align 8
  %.sroa.5.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 16
  %.sroa.5.0..sroa_cast = bitcast i8* %.sroa.5.0..sroa_idx to void (%struct.RuntimeContext.28*, i8*, i32)**
  %.sroa.5.0.copyload = load void (%struct.RuntimeContext.28*, i8*, i32)*, void (%struct.RuntimeContext.28*, i8*, i32)** %.sroa.5.0..sroa_cast, align 8
  %.sroa.7.0..sroa_idx = getelementptr inbounds i8, i8* %0, i64 24
  %.sroa.7.0..sroa_cast = bitcast i8* %.sroa.7.0..sroa_idx to void (%struct.RuntimeContext.28*, i8*)**
  %.sroa.7.0.copyload = load void (%struct.RuntimeContext.28*, i8*)*, void (%struct.RuntimeContext.28*, i8*)** %.sroa.7.0..sroa_cast, align 8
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
  %.not = icmp eq void (%struct.RuntimeContext.28*, i8*)* %.sroa.4.0.copyload, null
  br i1 %.not, label %7, label %6

6:                                                ; preds = %3
  call void %.sroa.4.0.copyload(%struct.RuntimeContext.28* noundef %.sroa.0.0.copyload, i8* noundef nonnull %5) #1
  br label %7

7:                                                ; preds = %6, %3
  %8 = bitcast %struct.RuntimeContext.28* %.sroa.0.0.copyload to i8*
  %9 = bitcast %struct.RuntimeContext.28* %4 to i8*
  call void @llvm.memcpy.p0i8.p0i8.i64(i8* noundef nonnull align 8 dereferenceable(32) %9, i8* noundef nonnull align 8 dereferenceable(32) %8, i64 32, i1 false)
  %10 = getelementptr inbounds %struct.RuntimeContext.28, %struct.RuntimeContext.28* %4, i64 0, i32 2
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
  call void %.sroa.5.0.copyload(%struct.RuntimeContext.28* noundef nonnull %4, i8* noundef nonnull %5, i32 noundef %.02039) #1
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
  call void %.sroa.5.0.copyload(%struct.RuntimeContext.28* noundef nonnull %4, i8* noundef nonnull %5, i32 noundef %.0) #1
  %.not25.not = icmp sgt i32 %.0, %23
  br i1 %.not25.not, label %.lr.ph42, label %.loopexit.loopexit47, !llvm.loop !10

.loopexit.loopexit:                               ; preds = %.lr.ph
  br label %.loopexit

.loopexit.loopexit47:                             ; preds = %.lr.ph42
  br label %.loopexit

.loopexit:                                        ; preds = %.loopexit.loopexit47, %.loopexit.loopexit, %19, %11, %7
  %.not24 = icmp eq void (%struct.RuntimeContext.28*, i8*)* %.sroa.7.0.copyload, null
  br i1 %.not24, label %25, label %24

24:                                               ; preds = %.loopexit
  call void %.sroa.7.0.copyload(%struct.RuntimeContext.28* noundef %.sroa.0.0.copyload, i8* noundef nonnull %5) #1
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
